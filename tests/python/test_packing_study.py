# SPDX-License-Identifier: MIT
# The jammed-packing study (verification/packing/packing_study.py, docs/verification.md): its
# geometry (random placement without overlap, contacts counted by shape), and its quick preset
# end to end, which the main job runs to regenerate results/packing.{md,png}.
import csv
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "verification" / "packing"))
packing_study = pytest.importorskip("packing_study")
D = packing_study.D


def test_segment_distance_of_known_pairs():
    p = np.array([[0.0, 0, 0], [0, 0, 0], [0, 0, 0]])
    q = np.array([[1.0, 0, 0], [1, 0, 0], [1, 0, 0]])
    p2 = np.array([[0.5, 1, -1], [2, 0, 0], [0.2, 0.3, 0]])
    q2 = np.array([[0.5, 1, 1], [3, 0, 0], [0.8, 0.3, 0]])  # crossing above, in line beyond, parallel
    assert np.allclose(packing_study.segment_distance(p, q, p2, q2), [1.0, 1.0, 0.3])


@pytest.mark.parametrize("kind,aspect,alpha", [("spherocylinder", 1.0, None), ("superposed", 1.0, 0.5)])
def test_random_placement_leaves_no_overlap_and_contacts_count_touching_bodies(kind, aspect, alpha):
    g = packing_study.geometry(kind, aspect, alpha)
    side = 8 * D
    x, a = packing_study.random_packing(g, 40, side, np.random.default_rng(3))
    z, pairs = packing_study.contacts(g, x, a, side)
    assert z.sum() == 0 and not pairs
    # Two parallel bodies side by side across the periodic face, their surfaces 1e-3 d into each other.
    x2 = np.array([[0.2 * D, 4 * D, 4 * D], [side - 0.799 * D, 4 * D, 4 * D]])
    a2 = np.array([[0.0, 0, 1], [0, 0, 1]])
    z, pairs = packing_study.contacts(g, x2, a2, side)
    assert list(z) == [1, 1]
    x2[1, 0] -= 0.002 * D  # apart by 1e-3 d
    assert list(packing_study.contacts(g, x2, a2, side)[0]) == [0, 0]


def test_volumes_and_rattlers():
    assert math.isclose(packing_study.body_volume(packing_study.geometry("sphere", 0.0, None)), math.pi / 6 * D ** 3)
    dimer = packing_study.geometry("bumpy", 1.0, None)  # two touching spheres
    assert dimer["spheres"] == 2 and math.isclose(packing_study.body_volume(dimer), math.pi / 3 * D ** 3)
    # A chain of contacts: every body has fewer than 2 contacts once its end is gone.
    keep, _ = packing_study.non_rattlers(np.array([1, 2, 2, 1]), [(0, 1), (1, 2), (2, 3)], 2)
    assert not keep.any()


def test_quick_preset_writes_the_table_and_figure(rodem_exe, tmp_path):
    # The quick preset's spheres and dimers, 3 packings each (about 1 min on 2 cores; the
    # spherocylinders, 180 of them, would double it: the main job runs the whole preset).
    models = ["sphere", "superposed 0.5 at 0.45"]
    r = subprocess.run([sys.executable, str(ROOT / "verification" / "packing" / "packing_study.py"), "--preset", "quick",
                        "--out", str(tmp_path), "--rodem", rodem_exe, "--jobs", "2", "--models", *models],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    rows = list(csv.DictReader(open(tmp_path / "packing.csv")))
    assert [r["label"] for r in rows] == models
    sphere = rows[0]
    assert abs(float(sphere["phi_j"]) - 0.64) < 0.015, sphere  # (0.636 ± 0.004 at 116 spheres)
    assert 5.5 < float(sphere["z_nr"]) < 6.5, sphere  # isostatic
    for row in rows:
        assert not row["error"], row
        phi = float(row["phi_j"])
        assert 0.55 < phi < 0.8, row  # jammed, not crystallised
        assert float(row["ke"]) < 1e-2 and abs(float(row["p_ratio"]) - 1.0) < 0.1, row  # settled
    assert (tmp_path / "packing.md").read_text().count("\n| ") == len(rows) + 1
    assert (tmp_path / "packing.png").exists()
