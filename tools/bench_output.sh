#!/usr/bin/env bash
# Output cost: MB of MCAP log per simulated second per 100k moving (fluid + piston) particles,
# the writer thread's throughput, and whether the solver waited on the writer or frames were
# skipped (from summary.json). Not a test: numbers vary with the machine and its load.
# Usage: tools/bench_output.sh [OUT_DIR_OF_A_FINISHED_RUN ...]  (after cargo build --release)
# With no argument it runs: the default scene to 10 s with default output settings; the same
# at 50 frames per simulated second; the full-size scene (161k moving particles) for 0.05 s
# with a frame every step.
set -euo pipefail
R=${RUNUP:-target/release/runup}

report() {
  local dir=$1 label=$2
  "$R" info "$dir/run.mcap" > "$dir/info.txt"
  python3 - "$dir" "$label" <<'PY'
import json, sys
d, label = sys.argv[1], sys.argv[2]
s = json.load(open(f"{d}/summary.json"))
moving = s["particles"]["fluid"] + s["particles"]["piston"]
raw = 0
for line in open(f"{d}/info.txt"):
    f = line.split()
    if f and f[0].startswith("/"):
        raw += int(f[3])
mb = s["mcap_bytes"] / 1e6
busy = max(s["writer_busy_s"], 1e-9)
print(f"{label}: {moving} moving particles, {s['frames_written']} frames ({s['frames_skipped']} skipped), "
      f"sim {s['sim_time']:.2f} s in {s['wall_s']:.1f} s wall; log {mb:.2f} MB "
      f"({mb / s['sim_time'] / (moving / 1e5):.2f} MB per simulated s per 100k moving particles); "
      f"writer busy {s['writer_busy_s']:.2f} s: {raw / 1e6 / busy:.0f} MB/s of messages in, "
      f"{mb / busy:.0f} MB/s of log out; solver waited {s['solver_wait_s']:.4f} s in {s.get('solver_waits', '?')} sends that found a full channel")
PY
}

if [ $# -gt 0 ]; then
  for d in "$@"; do report "$d" "$d"; done
  exit 0
fi
out=$(mktemp -d)
"$R" run --overwrite --until 10 --out "$out/default" >/dev/null 2>&1
report "$out/default" "default scene, default output (a frame per simulated s), 10 s"
"$R" run --overwrite --until 4 --out "$out/fast" --set run.frame_interval=0.02 >/dev/null 2>&1
report "$out/fast" "default scene, 50 frames per simulated s, 4 s"
"$R" run configs/debroux2001.toml --until 0.05 --out "$out/full" --set run.frame_interval=0.001 \
  --set checkpoint.at_end=false >/dev/null 2>&1
report "$out/full" "full-size scene, a frame every step, 0.05 s"
rm -rf "$out"
