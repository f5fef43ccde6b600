#!/usr/bin/env bash
# Stability map (dt / t_c from 0.01 to 1; linear and Hertz; impacts, rod, settled pile, flat rod,
# settled pile of alpha = 0.9 rods) and the alpha = 0.9 pile settled at the automatic dt.
set -euo pipefail
cmake --build build --target rodem_stability -j2 > /dev/null
build/rodem_stability results
/usr/bin/python3 verification/stability/plot.py results
# Conservation: e = 1 rods in a closed box, 1e6 steps; two colliding rods' total angular momentum.
cmake --build build --target rodem_conservation -j2 > /dev/null
build/rodem_conservation results 1000000 | tee results/conservation.txt
# Headline for docs/verification.md ("Limits and guarantees").
/usr/bin/python3 - <<'PY'
import csv
rows = list(csv.DictReader(open("results/stability_limits.csv")))
cons = open("results/conservation.txt").read().strip().splitlines()[0]
out = ["| law | case | largest stable dt / t_c found | refused above dt / t_c | automatic dt / t_c |", "|---|---|---|---|---|"]
for r in rows:
    out.append(f"| {r['law']} | {r['case'].replace('_', ' ')} | {float(r['largest_stable_dt_over_tc']):g} | "
               f"{float(r['solver_stability_limit_over_tc']):g} | {float(r['auto_dt_over_tc']):g} |")
out += ["", "| law | alpha = 0.9 pile at the automatic dt | dt / t_c | kinetic energy after settling / (M g d) | "
        "energy gain while held / (M g d) | stable |", "|---|---|---|---|---|---|"]
for r in csv.DictReader(open("results/stability_auto_dt.csv")):
    out.append(f"| {r['law']} | {float(r['steps_per_contact']):g} steps per contact, {float(r['settle_time']):g} s | "
               f"{float(r['dt_over_tc']):g} | {float(r['ke_settled_over_Mgd']):.3g} | "
               f"{float(r['energy_gain_held_over_Mgd']):.3g} | {'yes' if r['stable'] == '1' else '**no**'} |")
out += ["", f"`{cons}`"]
open("results/limits_headline.md", "w").write("\n".join(out) + "\n")
PY
