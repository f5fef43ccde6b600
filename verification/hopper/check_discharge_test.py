#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""check_discharge.py passes a hopper that emptied and fails one that an arch kept half full (the
main job's hopper check): discharge.csv files written as `rodem run` writes them."""
import os
import subprocess
import sys
import tempfile

here = os.path.dirname(os.path.abspath(__file__))
check = os.path.join(here, "check_discharge.py")


def run_dir(root, name, rows):
    d = os.path.join(root, name)
    os.makedirs(d)
    with open(os.path.join(d, "discharge.csv"), "w") as f:
        f.write("t,discharged_mass,discharged_count,in_hopper_count,flow_rate\n")
        for t, out, held in rows:
            f.write(f"{t},{out * 1.4e-5},{out},{held},0\n")
    return d


with tempfile.TemporaryDirectory() as root:
    emptied = run_dir(root, "emptied", [(0.5, 0, 250), (1.0, 0, 400), (1.5, 380, 0), (2.0, 400, 0)])
    nearly = run_dir(root, "nearly", [(1.0, 0, 400), (2.0, 360, 40)])
    arched = run_dir(root, "arched", [(1.0, 0, 400), (1.3, 215, 185), (2.0, 215, 185)])
    ok = subprocess.run([sys.executable, check, emptied, nearly], capture_output=True, text=True)
    assert ok.returncode == 0, ok
    assert "400 of 400 rods discharged (100.0 %)" in ok.stdout and "(90.0 %)" in ok.stdout, ok.stdout
    bad = subprocess.run([sys.executable, check, emptied, arched], capture_output=True, text=True)
    assert bad.returncode == 1, bad
    assert "215 of 400 rods discharged (53.8 %): BELOW 90 %" in bad.stdout, bad.stdout
    assert "arched did not empty" in bad.stderr, bad.stderr
    strict = subprocess.run([sys.executable, check, nearly, "--min", "0.95"], capture_output=True, text=True)
    assert strict.returncode == 1, strict
print("check_discharge: passes emptied hoppers, fails an arched one")
