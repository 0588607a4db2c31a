#!/usr/bin/env bash
# Instruction-count guard for the solver's step (not run in CI by default): valgrind's callgrind
# counts the instructions executed inside `Solver::step` (stages/solver/src/integrate.rs) during
# `runup bench --case still_water --steps 20` on one thread, and this prints them per fluid
# particle-step. Unlike wall time, the count barely moves with machine load (≈0.1%), so a
# regression guard can use it with a generous margin.
#
# Usage: tools/callgrind_step.sh [PARTICLES]    (default 5000 fluid: ~1–2 min under valgrind)
#        MAX_IR=60000 tools/callgrind_step.sh    fails (exit 1) above 60,000 instructions per
#                                                particle-step
# Needs valgrind (apt-get install valgrind) and python3. Valgrind has no AVX-512, so the f32
# lanes run their AVX2 copy here (--set solver.simd=avx2; the same bits, more instructions).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "callgrind_step.sh: valgrind is not installed (apt-get install valgrind)" >&2; exit 1; }
N=${1:-5000}
STEPS=20
WARMUP=2
cargo build --release -q
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# Collection is on only inside Solver::step, so scene generation and set-up are not counted;
# warm-up steps are, hence the (STEPS + WARMUP) below.
valgrind --tool=callgrind --callgrind-out-file="$out/cg.out" --collect-atstart=no \
  --toggle-collect='*<impl runup_solver::Solver>::step' \
  target/release/runup bench --json --case still_water --particles "$N" --steps "$STEPS" \
  --warmup "$WARMUP" --threads 1 --set solver.simd=avx2 >"$out/bench.json" 2>"$out/valgrind.log" \
  || { cat "$out/valgrind.log" >&2; exit 1; }
python3 - "$out/cg.out" "$out/bench.json" "$STEPS" "$WARMUP" "${MAX_IR:-}" <<'PY'
import json, sys
cg, js, steps, warmup, limit = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
ir = None
for line in open(cg):
    if line.startswith(("summary:", "totals:")):
        ir = int(line.split()[1])
        break
if ir is None:
    sys.exit("callgrind_step.sh: no instruction total in the callgrind output")
r = json.loads(open(js).read())
if r["lost"]:
    sys.exit(f"callgrind_step.sh: {r['lost']} particles were lost; the count per particle-step is off")
fluid = r["particles"]["fluid"]
per = ir / (fluid * (steps + warmup))
print(f"{ir} instructions in Solver::step over {steps + warmup} steps of {fluid} fluid particles "
      f"({r['neighbours_per_particle']:.1f} neighbours): {per:.0f} per particle-step, "
      f"{ir / (r['interactions_per_step'] * (steps + warmup)):.0f} per interaction "
      f"(revision {r['git_revision']})")
if limit and per > float(limit):
    sys.exit(f"callgrind_step.sh: {per:.0f} instructions per particle-step exceeds MAX_IR = {limit}")
PY
