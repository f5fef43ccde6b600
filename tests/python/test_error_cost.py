# SPDX-License-Identifier: MIT
# The cost-at-equal-error benchmark's pieces (bench/error_cost/README.md): the peers' closed form,
# rodem's binary impacts through the benchmark's own scene writer and reader (second order), and
# the report's reading of a sweep (steps at a tolerance, the fitted cost line).
import math
import shutil
import subprocess
import sys

import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "bench" / "error_cost"))
common = pytest.importorskip("common")
binary = pytest.importorskip("binary")
report = pytest.importorskip("report")


def unclipped_rebound(zeta, steps=200000):
    """x'' = -x - 2 zeta x' from x = 0, x' = 1 until x returns to 0 (RK4): the rebound ratio."""
    x, v, h = 0.0, 1.0, 2.0 * math.pi / steps
    f = lambda x_, v_: (v_, -x_ - 2.0 * zeta * v_)
    while True:
        k1 = f(x, v)
        k2 = f(x + 0.5 * h * k1[0], v + 0.5 * h * k1[1])
        k3 = f(x + 0.5 * h * k2[0], v + 0.5 * h * k2[1])
        k4 = f(x + h * k3[0], v + h * k3[1])
        xn = x + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        vn = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        if xn < 0.0:
            return -(v + (vn - v) * x / (x - xn))
        x, v = xn, vn


@pytest.mark.parametrize("e", [0.3, 0.5, 0.9])
def test_the_peers_damping_rebounds_with_e(e):
    assert unclipped_rebound(common.zeta_unclipped(e)) == pytest.approx(e, rel=1e-5)
    # LAMMPS's gamma_n (per unit mass): 2 zeta w0.
    k, m = 2.0e5, math.pi / 12.0
    assert common.gamma_per_mass(k, m, e) == pytest.approx(2 * common.zeta_unclipped(e) * math.sqrt(k / m))


def rodem_binary_error(rodem, tmp_path, e, spc):
    pairs, duration, _ = binary.layout(20, e, 7)
    d = tmp_path / f"spc{spc}"
    d.mkdir()
    binary.rodem_scene(d / "scene.toml", pairs, e, spc, duration)
    _, _, summ = common.rodem_run(rodem, d / "scene.toml", d / "out", d / "log.txt")
    st = common.read_rodem_state(d / "out" / "final_state.csv")
    assert summ["n_bodies"] == 40
    return binary.errors([st[2 * k]["vx"] for k in range(20)], [st[2 * k + 1]["vx"] for k in range(20)], e)[0]


def test_rodem_binary_impacts_are_second_order(rodem_exe, tmp_path):
    coarse, fine = (rodem_binary_error(rodem_exe, tmp_path, 0.5, s) for s in (16, 32))
    assert fine < 0.005
    assert coarse / fine > 3.0  # halving dt: 4x for second order, 2x for first


@pytest.mark.skipif(shutil.which("lmp") is None, reason="no LAMMPS (lmp)")
def test_lammps_binary_impacts_are_first_order(tmp_path):
    e = 0.5
    pairs, duration, n = binary.layout(200, e, 7)
    t_c = common.contact_time_unclipped(binary.K_N, binary.MASS / 2.0, e)
    errs = []
    for spc in (32, 128):
        d = tmp_path / f"spc{spc}"
        d.mkdir()
        dt = t_c / spc
        binary.lammps_inputs(d, pairs, n, e, dt, round(duration / dt))
        subprocess.run(["lmp", "-in", "in.pairs", "-log", "log.lammps", "-screen", "none"], cwd=d, check=True)
        du = common.read_dump(d / "final.dump")
        errs.append(binary.errors([du[2 * k + 1]["vx"] for k in range(200)], [du[2 * k + 2]["vx"] for k in range(200)], e)[0])
    assert 2.0 < errs[0] / errs[1] < 8.0  # 4x the steps: 4x less error at first order (16x at second)


def test_the_report_reads_steps_and_times_off_the_sweep():
    # error = 1 / spc^2, loop = 0.1 + 0.01 steps, steps = 3 spc
    pts = [{"steps_per_contact": s, "error_rms": 1.0 / s ** 2, "steps": 3 * s, "loop_s": 0.1 + 0.03 * s}
           for s in (4, 8, 16, 32, 64)]
    spc, note = report.reach(pts, 1e-3)
    assert note == "" and spc == pytest.approx(math.sqrt(1e3), rel=1e-9)
    assert report.reach(pts, 1e-5) == (None, "not reached")
    assert report.reach(pts, 0.1)[1].startswith("coarsest")
    c0, c1, per_spc = report.cost_model(pts)
    assert (c0, c1, per_spc) == pytest.approx((0.1, 0.01, 3.0))
    # An error that comes back above the tolerance at a finer step does not count as reached there.
    pts[2]["error_rms"] = 2e-3
    f = math.log(1e-3 / 2e-3) / math.log((1.0 / 32 ** 2) / 2e-3)
    assert report.reach(pts, 1e-3)[0] == pytest.approx(16.0 * 2.0 ** f, rel=1e-9)
