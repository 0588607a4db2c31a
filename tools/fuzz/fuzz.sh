#!/usr/bin/env bash
# Runs runup's fuzz targets (docs/robustness.md) with cargo-fuzz on the stable toolchain
# (libFuzzer, `--sanitizer none`), each from its seeds, and fails on the first crash, abort,
# hang (an input over 10 s), or allocation over 2 GiB.
#
#   tools/fuzz/fuzz.sh [short]          every target for 100 000 runs, libFuzzer seed 1 (CI)
#   tools/fuzz/fuzz.sh long SECONDS     every target for SECONDS of wall time, random seed
#   tools/fuzz/fuzz.sh ... TARGET...    only these targets (names as in fuzz_targets/)
#
# RUNS (short mode) changes the run count. Installs cargo-fuzz if it is missing. Corpora grow
# under $CARGO_TARGET_DIR/fuzz-corpus/TARGET (default target/, ignored by git); the seeds
# (tools/fuzz/seeds/TARGET) and the inputs that once crashed (tools/fuzz/regressions/TARGET,
# read with them) are only read. A crashing input is written to
# tools/fuzz/artifacts/TARGET/ (ignored): reproduce it with
# `cargo fuzz run -s none TARGET FILE`, and once fixed keep it in tools/fuzz/regressions/TARGET/
# (replayed by `cargo test` in tools/fuzz).
set -euo pipefail
cd "$(dirname "$0")"

mode=${1:-short}
[ $# -gt 0 ] && shift
case "$mode" in
  short) limit=(-runs="${RUNS:-100000}" -seed=1) ;;
  long)
    secs=${1:?long mode needs SECONDS}
    shift
    limit=(-max_total_time="$secs")
    ;;
  *) echo "usage: $0 [short | long SECONDS] [TARGET...]" >&2; exit 2 ;;
esac
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scene dem_asc dem_xyz dem_geoclaw dem_hgt dem_geotiff \
  checkpoint checkpoint_body mcap_info mcap_frames)

if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "== installing cargo-fuzz"
  cargo install cargo-fuzz --version 0.13.2 --locked --quiet
fi

target_dir=${CARGO_TARGET_DIR:-$PWD/target}
start=$SECONDS
cargo fuzz build -s none
echo "fuzz build: $((SECONDS - start)) s"
# The binaries are run directly (as `cargo fuzz run` would, without its cargo call per target).
bin="$target_dir/$(rustc -vV | sed -n 's/^host: //p')/release"

total=0
for t in "${targets[@]}"; do
  corpus="$target_dir/fuzz-corpus/$t"
  mkdir -p "$corpus"
  log="$target_dir/fuzz-corpus/$t.log"
  t0=$SECONDS
  rc=0
  inputs=("seeds/$t")
  [ -d "regressions/$t" ] && inputs+=("regressions/$t")
  mkdir -p "artifacts/$t"
  RUST_BACKTRACE=1 "$bin/$t" -artifact_prefix="artifacts/$t/" "${limit[@]}" -timeout=10 -rss_limit_mb=2048 \
    -malloc_limit_mb=2048 -print_final_stats=1 "$corpus" "${inputs[@]}" >"$log" 2>&1 || rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1 || true)
  echo "fuzz $t: ${runs:-?} runs in $((SECONDS - t0)) s, ${cov:-cov: ?}, corpus $(ls "$corpus" | wc -l) inputs"
  if [ "$rc" -ne 0 ]; then
    echo "fuzz $t FAILED (exit $rc); from its log ($log):" >&2
    grep -m1 -A30 -E "panicked|ERROR: libFuzzer|out-of-memory|malloc\(" "$log" >&2 || tail -n 30 "$log" >&2
    grep -E "Test unit written to" "$log" >&2 || true
    exit 1
  fi
  total=$((total + ${runs:-0}))
done
echo "fuzz: ${#targets[@]} targets, $total runs, 0 crashes, $((SECONDS - start)) s"
