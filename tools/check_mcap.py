#!/usr/bin/env python3
"""Independent check of a runup MCAP log with readers runup did not write.

Usage: check_mcap.py RUN_DIR

- reads every message with the official `mcap` reader, CRC validation on;
- decodes every /particles and /boundary message into the official foxglove.PointCloud class
  (`mcap-protobuf-support` + `foxglove-schemas-protobuf`) and checks stride and point count;
- validates every /diagnostics message against the JSON Schema stored in the log;
- compares the /diagnostics messages with RUN_DIR/diagnostics.csv row by row and the message
  counts with RUN_DIR/summary.json;
- validates every /gauges message against its JSON Schema and compares it with
  RUN_DIR/gauges.csv; decodes /inundation into the official foxglove.Grid class and checks its
  size against RUN_DIR/inundation_max_depth.asc.
Exits non-zero with a message on the first mismatch.
"""
import csv
import json
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.Grid_pb2 import Grid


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
    summary = json.loads((run / "summary.json").read_text())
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
            elif channel.topic == "/diagnostics":
                rec = json.loads(message.data)
                check_schema(rec, json.loads(schema.data))
                if abs(rec["sim_time"] * 1e9 - message.log_time) > 1.0:
                    fail(f"/diagnostics log_time {message.log_time} != sim_time {rec['sim_time']}")
                diags.append(rec)
            elif channel.topic == "/gauges":
                rec = json.loads(message.data)
                check_schema(rec, json.loads(schema.data))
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
    print(f"check_mcap: ok: {counts} (CRCs validated, PointClouds and Grid decoded, diagnostics and gauges schema-valid)")


if __name__ == "__main__":
    main()
