#!/usr/bin/env bash
# Checkpoint cost on the default scene: bytes per particle, compression ratio, write rate per
# zstd level, and the step rate with a checkpoint every ~15 steps against none.
# Usage: tools/bench_checkpoints.sh  (after cargo build --release). Not a test: numbers vary.
set -euo pipefail
R=${RUNUP:-target/release/runup}
out=$(mktemp -d)
for lvl in 1 3 9 19; do
  rm -rf "$out/cb"
  "$R" run --overwrite --until 3 --out "$out/cb" --set checkpoint.interval=0.1 --set checkpoint.level=$lvl >/dev/null 2>&1
  python3 - "$out/cb/summary.json" "$lvl" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); lvl = sys.argv[2]
n = s['particles']['fluid'] + s['particles']['boundary'] + s['particles']['piston']
per = s['checkpoint_bytes'] / s['checkpoints_written']
print(f"level {lvl}: {s['checkpoints_written']} checkpoints, {per / n:.1f} B/particle, ratio {97 * n / per:.1f}, "
      f"{97 * n * s['checkpoints_written'] / s['checkpoint_busy_s'] / 1e6:.0f} MB/s raw, {s['steps'] / s['wall_s']:.1f} steps/s")
PY
done
rm -rf "$out/cb"
"$R" run --overwrite --until 3 --out "$out/cb" --set checkpoint.at_end=false >/dev/null 2>&1
python3 -c "import json; s=json.load(open('$out/cb/summary.json')); print(f\"no checkpoints: {s['steps'] / s['wall_s']:.1f} steps/s\")"
rm -rf "$out"
