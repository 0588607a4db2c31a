#!/usr/bin/env python3
"""Compares two runs of one scene (output folders): the final particle state hash must be
equal, and diagnostics.csv equal column by column, bitwise except the energy ledger's columns
(paddle work and viscous dissipation, summed per rank then over ranks: 1e-12 relative).
Usage: compare_runs.py ONE_PROCESS_DIR MANY_RANKS_DIR RANKS"""
import csv
import json
import sys

LEDGER = {"paddle_work", "paddle_power", "dissipated", "dissipation_rate", "damping_loss",
          "budget_residual"}

one, many, ranks = sys.argv[1], sys.argv[2], int(sys.argv[3])
a = json.load(open(f"{one}/summary.json"))
b = json.load(open(f"{many}/summary.json"))
if b.get("ranks") != ranks:
    sys.exit(f"FAIL: {many} ran on {b.get('ranks')} ranks, expected {ranks}")
if a["final_state_hash"] != b["final_state_hash"]:
    sys.exit(f"FAIL: final state {b['final_state_hash']} on {ranks} ranks, "
             f"{a['final_state_hash']} on one process")
if a["particles_lost"] != b["particles_lost"] or a["steps"] != b["steps"]:
    sys.exit("FAIL: steps or lost particles differ")
ra = list(csv.reader(open(f"{one}/diagnostics.csv")))
rb = list(csv.reader(open(f"{many}/diagnostics.csv")))
if len(ra) != len(rb) or ra[0] != rb[0]:
    sys.exit("FAIL: diagnostics.csv rows or header differ")
worst = 0.0
for x, y in zip(ra[1:], rb[1:]):
    for name, u, v in zip(ra[0], x, y):
        if u == v:
            continue
        if name not in LEDGER:
            sys.exit(f"FAIL: diagnostics column {name}: {u} vs {v}")
        fu, fv = float(u), float(v)
        rel = abs(fu - fv) / max(abs(fu), abs(fv), 1e-300)
        worst = max(worst, rel)
        if rel > 1e-12:
            sys.exit(f"FAIL: ledger column {name}: {u} vs {v} ({rel:.1e} relative)")
print(f"   {ranks} ranks = one process: state {b['final_state_hash']}, {len(ra) - 1} diagnostics "
      f"rows equal (ledger within {worst:.1e}); {b['exchange_bytes_per_step']:.0f} B sent and "
      f"{b['halo_particles_per_step']:.0f} halo copies per step on rank 0")
