#!/usr/bin/env bash
# The table of docs/performance.md, "Before the hot-loop work": every `runup bench` case at 1 and 2
# threads, each 1-thread run followed at once by its 2-thread run (so the ratio compares runs
# minutes apart, not an hour), as a Markdown table on stdout; the JSON lines go to $OUT (default
# target/bench.jsonl).
# Usage: tools/bench_table.sh [runup bench args; default --steps 5 --repeat 3]  (~5 min on 2
# cores). Not a test: wall-clock figures move with whatever else the machine runs; the fastest
# of the --repeat blocks is the least disturbed.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
OUT=${OUT:-target/bench.jsonl}
ARGS=("$@")
[ $# -eq 0 ] && ARGS=(--steps 5 --repeat 3)
: >"$OUT"
for case in $(target/release/runup bench --list | awk '{print $1}'); do
  for t in 1 2; do
    target/release/runup bench --json --case "$case" --threads "$t" "${ARGS[@]}" >>"$OUT"
  done
done
python3 - "$OUT" <<'PY'
import json, sys
runs = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
by = {}
for r in runs:
    by.setdefault(r["case"], {})[r["threads"]] = r
r0 = runs[0]
print(f"revision {r0['git_revision']}, {r0['machine']['cpu_model']}, {r0['machine']['cores']} cores; "
      f"fastest of {r0['repeat']} blocks of {r0['steps']} steps after {r0['warmup_steps']} warm-up\n")
print("| case | threads | fluid / boundary | neighbours | s/step | particle-steps/s | per core | interactions/s per core | per CPU-s | CPU busy | search / interactions / integration | snapshot / step | B/particle (peak) | 2T/1T |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for case, t in by.items():
    for n in sorted(t):
        r = t[n]
        f = r["fractions"]
        ratio = ""
        if n == 2 and 1 in t:
            ratio = f"{r['particle_steps_per_s'] / t[1]['particle_steps_per_s']:.2f}"
        p = r["particles"]
        print(f"| {case} | {n} | {p['fluid']:,} / {p['boundary'] + p['piston']:,} | {r['neighbours_per_particle']:.1f} "
              f"| {r['time_per_step_s']:.3f} | {r['particle_steps_per_s']:.3g} | {r['particle_steps_per_s_per_core']:.3g} "
              f"| {r['interactions_per_s_per_core']:.3g} | {r['interactions_per_cpu_s']:.3g} | {100 * r['cpu_utilisation']:.0f}% "
              f"| {100 * f['search']:.1f}% / {100 * f['interactions']:.1f}% / {100 * f['integration']:.1f}% "
              f"| {100 * r['snapshot_per_step_fraction']:.1f}% | {r['bytes_per_particle']:.0f} ({r['peak_bytes_per_particle']:.0f}) | {ratio} |")
PY
