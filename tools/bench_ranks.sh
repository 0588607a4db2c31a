#!/usr/bin/env bash
# Benchmark (issue #11; not a test): 2 MPI ranks × 1 thread against 1 process × 2 threads
# and × 1 thread on one scene, alternating the three REPS times, with the halo and exchange
# volume per step. Needs Open MPI and the `mpi` build (tools/mpi_check.sh builds it).
# Usage: tools/bench_ranks.sh [SCENE] [UNTIL] [REPS] [--set k=v ...]
#   default: configs/dam_break.toml at dp = 3 mm (19k fluid, 64k boundary), to t = 0.01 s, 3
set -euo pipefail
cd "$(dirname "$0")/.."
SCENE=${1:-configs/dam_break.toml}
UNTIL=${2:-0.01}
REPS=${3:-3}
shift $(( $# < 3 ? $# : 3 ))
SETS=("$@")
[ ${#SETS[@]} -eq 0 ] && SETS=(--set particles.fluid_spacing=0.003)
SETS+=(--set run.frame_interval=0)
cargo build --release --features mpi -q
BIN=target/release/runup
[ "$(id -u)" = 0 ] && export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
OUT=$(mktemp -d)
echo "# $SCENE ${SETS[*]} to t = $UNTIL s; $(nproc) cores; load $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq 1 "$REPS"); do
  "$BIN" run "$SCENE" "${SETS[@]}" --until "$UNTIL" --threads 1 --out "$OUT/1x1-$r" >/dev/null 2>&1
  "$BIN" run "$SCENE" "${SETS[@]}" --until "$UNTIL" --threads 2 --out "$OUT/1x2-$r" >/dev/null 2>&1
  mpirun --oversubscribe -np 2 "$BIN" run "$SCENE" "${SETS[@]}" --until "$UNTIL" --threads 1 \
    --out "$OUT/2x1-$r" >/dev/null 2>&1
done
python3 - "$OUT" "$REPS" <<'PY'
import json, sys, statistics as st
out, reps = sys.argv[1], int(sys.argv[2])
rows = {}
for cfg in ["1x1", "1x2", "2x1"]:
    s = [json.load(open(f"{out}/{cfg}-{r}/summary.json")) for r in range(1, reps + 1)]
    rows[cfg] = s
hashes = {s["final_state_hash"] for v in rows.values() for s in v}
base = st.median(s["wall_s"] / s["steps"] for s in rows["1x1"])
p = rows["1x1"][0]["particles"]
print(f"# {p['fluid']} fluid, {p['boundary'] + p['piston']} boundary, "
      f"{rows['1x1'][0]['neighbours_per_particle']:.1f} neighbours; {rows['1x1'][0]['steps']} steps; "
      f"states identical: {len(hashes) == 1}")
print("| ranks × threads | wall s/step (median) | speed-up vs 1 × 1 | CPU s/step | exchange s/step (rank 0) | bytes sent/step (rank 0) | halo copies/step (rank 0) |")
print("|---|---|---|---|---|---|---|")
for cfg, v in rows.items():
    w = st.median(s["wall_s"] / s["steps"] for s in v)
    c = st.median(s["cpu_s"] / s["steps"] for s in v)
    x = st.median(s["exchange_s"] / s["steps"] for s in v)
    r, t = cfg.split("x")
    cpu = f"{c:.4f}" if r == "1" else "(rank 0 only)"
    print(f"| {r} × {t} | {w:.4f} | {base / w:.2f} | {cpu} | {x:.4f} | "
          f"{st.median(s['exchange_bytes_per_step'] for s in v):.0f} | "
          f"{st.median(s['halo_particles_per_step'] for s in v):.0f} |")
PY
rm -rf "$OUT"
