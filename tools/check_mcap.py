#!/usr/bin/env python3
"""Independent check of a runup MCAP log with readers runup did not write.

Usage: check_mcap.py RUN_DIR

- reads every message with the official `mcap` reader, CRC validation on;
- decodes every /particles and /boundary message into the official foxglove.PointCloud class
  (`mcap-protobuf-support` + `foxglove-schemas-protobuf`) and checks the stride against the
  fields and the point count against the diagnostics' fluid count plus the piston particles;
- decodes /terrain and /wavemaker into the official foxglove.SceneUpdate class: a valid
  indexed triangle mesh, one box per frame;
- validates every /gauges message against its JSON Schema and compares it with
  RUN_DIR/gauges.csv; decodes /inundation into the official foxglove.Grid class and checks its
  size against RUN_DIR/inundation_max_depth.asc;
- validates every /diagnostics message against the JSON Schema stored in the log
  (`jsonschema`, draft 2020-12), after checking the schema itself;
- if RUN_DIR/vtu/particles.pvd exists, reads every VTU it lists with `meshio` and checks the
  point count and the positions and density against the /particles message of that time, and
  RUN_DIR/vtu/boundary.vtu against the /boundary message; every array of point data, the
  cells (one vertex per point) and the .pvd (ElementTree) must read;
- compares the /diagnostics messages with RUN_DIR/diagnostics.csv row by row and the message
  counts with RUN_DIR/summary.json.
Exits non-zero with a message on the first mismatch.
"""
import csv
import json
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.Grid_pb2 import Grid
import jsonschema
import numpy as np
import xml.etree.ElementTree as ET

FIELD_SIZES = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 8: 8}  # foxglove NumericType -> bytes
NUMPY = {1: "u1", 2: "i1", 3: "<u2", 4: "<i2", 5: "<u4", 6: "<i4", 7: "<f4", 8: "<f8"}


def cloud_columns(cloud):
    """The cloud's fields as numpy arrays, by name."""
    dtype = np.dtype({"names": [f.name for f in cloud.fields],
                      "formats": [NUMPY[f.type] for f in cloud.fields],
                      "offsets": [f.offset for f in cloud.fields],
                      "itemsize": cloud.point_stride})
    return np.frombuffer(cloud.data, dtype=dtype)


def fail(msg):
    print(f"check_mcap: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def check_schema(value, schema, path="$"):
    """A small JSON Schema check: type, required, enum, properties (what runup's schema uses)."""
    t = schema.get("type")
    types = {"number": (int, float), "integer": (int,), "string": (str,), "object": (dict,),
             "null": (type(None),)}
    allowed = t if isinstance(t, list) else [t]
    if all(a in types for a in allowed) and (
        not any(isinstance(value, types[a]) for a in allowed) or isinstance(value, bool)
    ):
        fail(f"{path}: {value!r} is not of type {t}")
    if "enum" in schema and value not in schema["enum"]:
        fail(f"{path}: {value!r} not in {schema['enum']}")
    if t == "object":
        for key in schema.get("required", []):
            if key not in value:
                fail(f"{path}: missing required key {key}")
        for key, sub in schema.get("properties", {}).items():
            if key in value:
                check_schema(value[key], sub, f"{path}.{key}")


def main():
    run = Path(sys.argv[1])
    piston = 0
    summary = json.loads((run / "summary.json").read_text())
    piston = summary["particles"]["piston"]
    fluid_at = {}  # log_time -> fluid_particles, from /diagnostics
    clouds = {}  # log_time -> PointCloud of /particles
    boundary = None  # PointCloud of /boundary
    scene_counts = {"/terrain": 0, "/wavemaker": 0}
    rows = list(csv.DictReader(open(run / "diagnostics.csv")))
    counts = {}
    diags = []
    gauges = []
    grids = []
    with open(run / "run.mcap", "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        stats = reader.get_summary().statistics
        factory = DecoderFactory()
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic in ("/particles", "/boundary"):
                # Decode twice: with the schema the log carries, and with the official class.
                from_log = factory.decoder_for(channel.message_encoding, schema)(message.data)
                decoded = PointCloud.FromString(message.data)
                if from_log.SerializeToString() != decoded.SerializeToString():
                    fail(f"{channel.topic}: the log's schema and foxglove's PointCloud disagree")
                n = len(decoded.data) // decoded.point_stride
                if n * decoded.point_stride != len(decoded.data) or n == 0:
                    fail(f"{channel.topic} at {message.log_time}: {len(decoded.data)} bytes, stride {decoded.point_stride}")
                names = [fl.name for fl in decoded.fields]
                for want in ("x", "y", "z", "speed", "pressure", "density", "kind"):
                    if want not in names:
                        fail(f"{channel.topic}: field {want} missing from {names}")
                end = max(fl.offset + FIELD_SIZES[fl.type] for fl in decoded.fields)
                if end != decoded.point_stride or sum(FIELD_SIZES[fl.type] for fl in decoded.fields) != end:
                    fail(f"{channel.topic}: stride {decoded.point_stride} does not match the packed fields (end {end})")
                kinds = set(cloud_columns(decoded)["kind"].tolist())
                want_kinds = {1} if channel.topic == "/boundary" else {0, 2}
                if not kinds <= want_kinds:
                    fail(f"{channel.topic}: kinds {kinds}, expected a subset of {want_kinds}")
                if channel.topic == "/particles":
                    clouds[message.log_time] = decoded
                else:
                    boundary = decoded
            elif channel.topic in ("/terrain", "/wavemaker"):
                update = SceneUpdate.FromString(message.data)
                scene_counts[channel.topic] += 1
                if len(update.entities) != 1:
                    fail(f"{channel.topic}: {len(update.entities)} entities")
                e = update.entities[0]
                if e.frame_id != "world":
                    fail(f"{channel.topic}: frame {e.frame_id}")
                if channel.topic == "/terrain":
                    (tri,) = e.triangles
                    n = len(tri.points)
                    if len(tri.indices) == 0 or len(tri.indices) % 3 or max(tri.indices) >= n:
                        fail(f"/terrain: {len(tri.indices)} indices into {n} points")
                    if len(tri.colors) != n:
                        fail(f"/terrain: {len(tri.colors)} colours for {n} points")
                elif len(e.cubes) != 1 or min(e.cubes[0].size.x, e.cubes[0].size.y, e.cubes[0].size.z) <= 0:
                    fail(f"/wavemaker: expected one box of positive size, got {e.cubes}")
            elif channel.topic == "/diagnostics":
                rec = json.loads(message.data)
                js = json.loads(schema.data)
                jsonschema.Draft202012Validator.check_schema(js)
                try:
                    jsonschema.Draft202012Validator(js).validate(rec)
                except jsonschema.ValidationError as e:
                    fail(f"/diagnostics at {message.log_time}: {e.message}")
                check_schema(rec, js)
                fluid_at[message.log_time] = rec["fluid_particles"]
                if abs(rec["sim_time"] * 1e9 - message.log_time) > 1.0:
                    fail(f"/diagnostics log_time {message.log_time} != sim_time {rec['sim_time']}")
                diags.append(rec)
            elif channel.topic == "/gauges":
                rec = json.loads(message.data)
                js = json.loads(schema.data)
                try:
                    jsonschema.Draft202012Validator(js).validate(rec)
                except jsonschema.ValidationError as e:
                    fail(f"/gauges at {message.log_time}: {e.message}")
                check_schema(rec, js)
                gauges.append(rec)
            elif channel.topic == "/inundation":
                grids.append(Grid.FromString(message.data))
    if counts.get("/particles", 0) != summary["frames_written"]:
        fail(f"{counts.get('/particles', 0)} /particles messages, summary says {summary['frames_written']}")
    if len(diags) != len(rows) or len(rows) != summary["diagnostics_rows"]:
        fail(f"{len(diags)} /diagnostics messages, {len(rows)} CSV rows, summary {summary['diagnostics_rows']}")
    for rec, row in zip(diags, rows):
        for key in ("sim_time", "kinetic_energy", "potential_energy", "wave_speed"):
            if float(row[key]) != rec[key]:
                fail(f"{key}: CSV {row[key]} != MCAP {rec[key]}")
    matched = 0
    for t, cloud in clouds.items():
        n = len(cloud.data) // cloud.point_stride
        if t in fluid_at:
            matched += 1
            if n != fluid_at[t] + piston:
                fail(f"/particles at {t}: {n} points, diagnostics say {fluid_at[t]} fluid + {piston} piston")
    if clouds and matched == 0:
        fail("no /particles message shares a time with a /diagnostics record: point counts unchecked")
    if counts.get("/wavemaker", 0) not in (0, counts.get("/particles", 0)):
        fail(f"{counts.get('/wavemaker')} /wavemaker messages for {counts.get('/particles')} frames")
    pvd = run / "vtu" / "particles.pvd"
    vtus = 0
    if pvd.exists():
        import meshio
        by_time = {round(t * 1e-9, 9): c for t, c in clouds.items()}
        listed = [(ds.get("file"), by_time.get(round(float(ds.get("timestep")), 9)))
                  for ds in ET.parse(pvd).getroot().iter("DataSet")]
        if not listed:
            fail(f"{pvd} lists no files")
        for file, cloud in listed + [("boundary.vtu", boundary)]:
            if cloud is None:
                fail(f"{file}: no /particles or /boundary message for it")
            mesh = meshio.read(pvd.parent / file)
            cols = cloud_columns(cloud)
            if len(mesh.points) != len(cols):
                fail(f"{file}: meshio reads {len(mesh.points)} points, MCAP has {len(cols)}")
            xyz = np.stack([cols["x"], cols["y"], cols["z"]], axis=1)
            if not np.array_equal(mesh.points, xyz) or not np.array_equal(mesh.point_data["density"].reshape(-1), cols["density"]):
                fail(f"{file}: positions or density differ from the MCAP")
            for name in cols.dtype.names:
                if name not in ("x", "y", "z") and not np.array_equal(mesh.point_data[name].reshape(-1), cols[name]):
                    fail(f"{file}: point data {name} differs from the MCAP")
            if [(c.type, len(c.data)) for c in mesh.cells] != [("vertex", len(cols))]:
                fail(f"{file}: cells {[(c.type, len(c.data)) for c in mesh.cells]}, expected one vertex per point")
            vtus += 1
    gauge_csv = run / "gauges.csv"
    if gauge_csv.exists():
        grows = list(csv.DictReader(open(gauge_csv)))
        flat = [(g["sim_time"], name, v) for g in gauges for name, v in g.items() if name != "sim_time"]
        if len(flat) != len(grows):
            fail(f"{len(flat)} gauge readings in /gauges, {len(grows)} rows in gauges.csv")
        by_key = {(float(r["sim_time"]), r["gauge"]): r for r in grows}
        for t, name, v in flat:
            row = by_key.get((t, name))
            if row is None:
                fail(f"/gauges {name} at {t} is not in gauges.csv")
            eta = float(row["eta"])
            same = (v["eta"] is None and eta != eta) or v["eta"] == eta
            if not same or float(row["u"]) != v["u"] or float(row["depth"]) != v["depth"]:
                fail(f"gauges.csv row {row} != /gauges {name} at {t}: {v}")
    asc = run / "inundation_max_depth.asc"
    if asc.exists():
        header = dict(line.split() for line in asc.read_text().splitlines()[:6])
        if len(grids) != 1:
            fail(f"{len(grids)} /inundation messages, expected 1")
        grid = grids[0]
        nrows = len(grid.data) // grid.row_stride
        if grid.column_count != int(header["ncols"]) or nrows != int(header["nrows"]):
            fail(f"/inundation is {grid.column_count}x{nrows}, the grid file {header['ncols']}x{header['nrows']}")
        if [f.name for f in grid.fields][:4] != ["max_depth", "max_speed", "arrival", "time_wet"]:
            fail(f"/inundation fields {[f.name for f in grid.fields]}")
    if stats.message_count != sum(counts.values()):
        fail(f"statistics say {stats.message_count} messages, read {sum(counts.values())}")
    print(f"check_mcap: ok: {counts} (CRCs validated, PointClouds, SceneUpdates and Grid decoded, "
          f"{matched} point counts matched to diagnostics, diagnostics and gauges schema-valid, {vtus} VTU files read by meshio)")


if __name__ == "__main__":
    main()
