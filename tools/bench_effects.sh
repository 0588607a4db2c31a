#!/usr/bin/env bash
# Per-effect cost and idle-boundary cost (issue #6): CPU µs per fluid particle-step of
# dam_break_h13 with each effect switched on, against the case itself, and of still water in
# taller tanks (more idle wall particles above the water), in one run so the ratios compare.
# CPU time, because wall time on a shared machine measures the scheduler (docs/performance.md).
# Usage: tools/bench_effects.sh [PARTICLES] [STEPS]   (defaults 3e4 fluid, 3 blocks of 5 steps)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-3e4}
steps=${2:-5}
cargo build --release -q
out=$(mktemp)
for c in dam_break_h13 effect_wendland effect_artificial effect_laminar effect_molteni \
         effect_fourtakas effect_xsph effect_shifting effect_shifting_sun effect_tensile effect_dynamic \
         effect_repulsive effect_symplectic idle_boundary_x1 idle_boundary_x4 idle_boundary_x8; do
  target/release/runup bench --json --threads 1 --case "$c" --particles "$n" \
    --steps "$steps" --repeat 3 >> "$out"
done
python3 - "$out" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
print("| case | fluid | boundary | neighbours | CPU µs per particle-step | × first of its group |")
print("|---|---|---|---|---|---|")
base = None
for r in rows:
    us = 1e6 / r["particle_steps_per_cpu_s"]
    if r["case"] in ("dam_break_h13", "idle_boundary_x1"):
        base = us
    print(f"| {r['case']} | {r['particles']['fluid']} | {r['particles']['boundary']} | "
          f"{r['neighbours_per_particle']:.1f} | {us:.2f} | {us / base:.2f} |")
PY
rm -f "$out"
