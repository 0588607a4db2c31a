#!/usr/bin/env bash
# The MPI checks of issue #11 (run by .ci/run; needs Open MPI: Debian libopenmpi-dev
# openmpi-bin, and libclang-dev for rsmpi's bindgen):
#   1. the dam break and the default coast on 2 ranks (an id census after every step) give the
#      one-process particle states bit for bit (final state hash) and the same diagnostics
#      (every column bitwise but the energy ledger's, summed per rank: 1e-12 relative);
#   2. the dam break on 3 ranks rebalancing at every step (particles migrate between any ranks);
#   3. kill -9 one rank mid-run: mpirun stops the job with an error naming the signal; the
#      last checkpoint resumes on 2 ranks and ends in the one-process state, bit for bit.
# Usage: tools/mpi_check.sh [OUT]   (default target/ci-mpi)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-target/ci-mpi}
rm -rf "$OUT" && mkdir -p "$OUT"
cargo build --release --features mpi
BIN=target/release/runup
if [ "$(id -u)" = 0 ]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
MPIRUN=(mpirun --oversubscribe)
compare() { python3 tools/compare_runs.py "$@"; }

echo "-- dam break (f64 pairs): 1 process vs 2 ranks, to t = 0.1 s"
# The bitwise comparisons run the f64 pair passes: the f32 ones (the default preset's) agree
# across ranks to f32 rounding only (docs/scaling.md).
DB=(run --overwrite configs/dam_break.toml --until 0.1 --threads 1 --set solver.pair_precision=f64)
"$BIN" "${DB[@]}" --out "$OUT/db1" >/dev/null
"${MPIRUN[@]}" -np 2 "$BIN" "${DB[@]}" --census --out "$OUT/db2" >/dev/null
compare "$OUT/db1" "$OUT/db2" 2

echo "-- dam break: 3 ranks rebalancing at every step"
"${MPIRUN[@]}" -np 3 "$BIN" "${DB[@]}" --census --rebalance 0 --out "$OUT/db3" >/dev/null
compare "$OUT/db1" "$OUT/db3" 3

echo "-- the default coast (f64 pairs): 1 process vs 2 ranks, to t = 1 s"
# The scene asks for the f32 pair passes, which several ranks reproduce to rounding only
# (docs/scaling.md); the bitwise comparison runs the f64 ones.
COAST=(run --overwrite --until 1 --threads 1 --set solver.pair_precision=f64)
"$BIN" "${COAST[@]}" --out "$OUT/coast1" >/dev/null
"${MPIRUN[@]}" -np 2 "$BIN" "${COAST[@]}" --census --out "$OUT/coast2" >/dev/null
compare "$OUT/coast1" "$OUT/coast2" 2

echo "-- kill -9 one rank mid-run, then resume the last checkpoint on 2 ranks"
K="$OUT/kill"
"${MPIRUN[@]}" -np 2 "$BIN" "${DB[@]}" --out "$K" --set checkpoint.interval=0.01 \
  >"$OUT/kill.log" 2>&1 &
MP=$!
for _ in $(seq 1 600); do
  [ "$(ls "$K"/checkpoint-*.runup 2>/dev/null | wc -l)" -ge 2 ] && break
  sleep 0.1
done
RANK=$(pgrep -P "$MP" -f "runup run" | tail -1 || true)
if [ -z "$RANK" ]; then
  echo "FAIL: no rank process of mpirun $MP to kill (did the run end too soon?)"; exit 1
fi
kill -9 "$RANK"
if wait "$MP"; then
  echo "FAIL: mpirun exited 0 after a rank was killed"; exit 1
fi
if ! grep -qiE "signal 9|killed" "$OUT/kill.log"; then
  echo "FAIL: mpirun's error does not name the killed rank:"; cat "$OUT/kill.log"; exit 1
fi
grep -m1 -iE "signal 9|killed" "$OUT/kill.log" | sed 's/^/   mpirun: /'
CK=$(ls -t "$K"/checkpoint-*.runup | head -1)
"$BIN" checkpoint info "$CK" >"$OUT/checkpoint-info.txt"
sed -n '1,3s/^/   /p' "$OUT/checkpoint-info.txt"
"${MPIRUN[@]}" -np 2 "$BIN" resume "$CK" --until 0.1 --threads 1 --out "$K" >/dev/null
python3 - "$OUT/db1/summary.json" "$K/summary.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
if a["final_state_hash"] != b["final_state_hash"]:
    sys.exit(f"FAIL: resumed on 2 ranks: state {b['final_state_hash']}, one process {a['final_state_hash']}")
print(f"   resumed after the kill: final state {b['final_state_hash']} = one process's")
PY
echo "MPI checks passed"
