#!/usr/bin/env bash
# Soak benchmark (issue #7, not in CI): the default scene for FACTOR × its normal duration
# (default 10 × 100 s), then the stability suite's bounds over the whole run, from
# diagnostics.csv and summary.json. Exits non-zero if a bound is crossed.
# Usage: tools/soak.sh [FACTOR] [OUT]   (defaults 10, out/soak; e.g. `tools/soak.sh 0.4` for
# a 40 s check). Frames are off (run.frame_interval = 0) to keep the log small.
# SOAK_REPORT_ONLY=1 re-checks the bounds on OUT's existing outputs without running;
# SOAK_THREADS=N runs the solver on N threads (default all cores); SOAK_SET='key=value' adds
# one scene override (e.g. SOAK_SET='solver.density_diffusion.model="fourtakas"').
set -euo pipefail
cd "$(dirname "$0")/.."
factor=${1:-10}
out=${2:-out/soak}
end=$(python3 -c "print(100.0 * float('$factor'))")
if [ -z "${SOAK_REPORT_ONLY:-}" ]; then
  cargo build --release -q
  start=$(date +%s)
  extra=()
  if [ -n "${SOAK_SET:-}" ]; then extra=(--set "$SOAK_SET"); fi
  target/release/runup run --overwrite --out "$out" --threads "${SOAK_THREADS:-0}" \
    --set run.end_time="$end" --set run.frame_interval=0 "${extra[@]}" \
    > "$out.log" 2>&1 || { tail -20 "$out.log"; exit 1; }
  echo "soak: default scene to t = $end s in $(( $(date +%s) - start )) s wall"
fi
python3 - "$out/diagnostics.csv" "$out/summary.json" <<'PY'
import csv, json, math, sys
rows = [r for r in csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#"))]
num = lambda r, k: float(r[k])
t = [num(r, "sim_time") for r in rows]
stop = 10.0  # the default paddle stops at 10 s
settle = 2.0 * stop
nan = any(not math.isfinite(float(v)) for r in rows for k, v in r.items()
          if k != "dt_limit" and v not in ("", None))
dev = max(num(r, "density_dev_max") for r in rows)
vmax = max(num(r, "max_speed") for r in rows)
after = [r for r in rows if num(r, "sim_time") >= settle]
vmax_after = max((num(r, "max_speed") for r in after), default=0.0)
vmax_paddle = max((num(r, "max_speed") for r in rows if num(r, "sim_time") <= stop), default=0.0)
dts = [num(r, "dt") for r in rows if r["dt_limit"] != "cap"]
dt_ratio = min(dts) / dts[0]
e_settle = num(after[0], "total_energy") if after else float("nan")
rise = max((num(r, "total_energy") - e_settle for r in after), default=0.0)
work = num(rows[-1], "paddle_work")
resid = num(rows[-1], "budget_residual") / work if work > 0 else float("nan")
lost = int(float(rows[-1]["lost_particles"]))
fluid0 = int(float(rows[0]["fluid_particles"])) + int(float(rows[0]["lost_particles"]))
summary = json.load(open(sys.argv[2]))
bounds = [
    ("no NaN in any diagnostics row", not nan, "none" if not nan else "found"),
    # solver.density_range removes a particle at the start of the step after its density
    # left [0.7, 1.3], so a row may show one step's overshoot (measured 0.0005); a runaway
    # (the old bursts reached +186%) would cross 0.31 at once.
    ("max |rho/rho0 - 1| < 0.31 (solver.density_range, + one step)", dev < 0.31, f"{dev:.4f}"),
    ("dt never below 0.2 x the first dt", dt_ratio > 0.2, f"{dt_ratio:.3f}"),
    # Spray the paddle threw up at up to vmax_paddle falls back at about that speed; a burst
    # (a particle squeezed between boundary particles) reaches thousands of m/s.
    (f"max speed after {settle:g} s < 1.25 x the paddle phase's ({vmax_paddle:.1f} m/s)",
     vmax_after < 1.25 * vmax_paddle, f"{vmax_after:.1f} m/s"),
    (f"KE + PE after {settle:g} s never above its value then (+0.1% of paddle work)",
     rise < 1e-3 * work, f"{rise:+.4e} J ({rise / work:+.2e} of W)"),
    ("energy-budget residual < 10% of the paddle work", resid < 0.10, f"{resid:.4f}"),
]
print(f"rows {len(rows)}, t = {t[0]:g} .. {t[-1]:g} s, steps {summary.get('steps')}; "
      f"max speed {vmax:.1f} m/s; lost {lost} of {fluid0} fluid ({100.0 * lost / fluid0:.2f}%)")
ok = True
for name, good, value in bounds:
    print(f"  {'PASS' if good else 'FAIL'}  {name}: {value}")
    ok &= good
sys.exit(0 if ok else 1)
PY
