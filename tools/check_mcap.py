#!/usr/bin/env python3
"""Independent check of a runup MCAP log with readers runup did not write.

Usage: check_mcap.py RUN_DIR

- reads every message with the official `mcap` reader, CRC validation on;
- decodes every /particles and /boundary message into the official foxglove.PointCloud class
  (`mcap-protobuf-support` + `foxglove-schemas-protobuf`) and checks stride and point count;
- validates every /diagnostics message against the JSON Schema stored in the log;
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


def fail(msg):
    print(f"check_mcap: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def check_schema(value, schema, path="$"):
    """A small JSON Schema check: type, required, enum, properties (what runup's schema uses)."""
    t = schema.get("type")
    types = {"number": (int, float), "integer": (int,), "string": (str,), "object": (dict,)}
    if t in types and (not isinstance(value, types[t]) or isinstance(value, bool)):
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
    if counts.get("/particles", 0) != summary["frames_written"]:
        fail(f"{counts.get('/particles', 0)} /particles messages, summary says {summary['frames_written']}")
    if len(diags) != len(rows) or len(rows) != summary["diagnostics_rows"]:
        fail(f"{len(diags)} /diagnostics messages, {len(rows)} CSV rows, summary {summary['diagnostics_rows']}")
    for rec, row in zip(diags, rows):
        for key in ("sim_time", "kinetic_energy", "potential_energy", "wave_speed"):
            if float(row[key]) != rec[key]:
                fail(f"{key}: CSV {row[key]} != MCAP {rec[key]}")
    if stats.message_count != sum(counts.values()):
        fail(f"statistics say {stats.message_count} messages, read {sum(counts.values())}")
    print(f"check_mcap: ok: {counts} (CRCs validated, PointClouds decoded, diagnostics schema-valid)")


if __name__ == "__main__":
    main()
