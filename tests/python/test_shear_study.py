# SPDX-License-Identifier: MIT
# The shear study's scenes (verification/shear/shear_study.py): the log pile has an even number of
# layers, so that the top layer crosses the bottom one across the sheared faces; with an odd number
# the two lie parallel and in register there, and a fast pressure control crushes the bumps of one
# onto the other's as the shear drags them lengthwise (docs/shear.md).
import json
import math
import re
import sys

import pytest

from conftest import ROOT, run_cli

sys.path.insert(0, str(ROOT / "verification" / "shear"))
shear_study = pytest.importorskip("shear_study")


def rod_axes(text):
    return [tuple(float(v) for v in m.split(",")) for m in re.findall(r"axis = \[([^\]]*)\]", text)]


def rod_heights(text):
    return [float(m.split(",")[2]) for m in re.findall(r"position = \[([^\]]*)\]", text)]


@pytest.mark.parametrize("length_d,min_rods", [(4, 100), (5, 300)])
def test_the_top_layer_crosses_the_bottom_one(length_d, min_rods):
    text, _, _, n_rods = shear_study.scene("bumpy", length_d, 0.1, 0.5, min_rods, 20.0)
    z, axes = rod_heights(text), rod_axes(text)
    assert len(z) == n_rods >= 500
    layers = sorted(set(round(v, 9) for v in z))
    assert len(layers) % 2 == 0
    along_x = lambda layer: [abs(a[0]) > 0.9 for a, h in zip(axes, z) if round(h, 9) == layer]
    assert all(along_x(layers[0])) and not any(along_x(layers[-1]))


def fast_control_scene(tmp_path, even):
    """Bumpy rods of 5 d at I = 0.03 with the box-height control relaxing over 5 t_i (a strain
    of 0.16) instead of the study's half strain unit."""
    text = shear_study.scene("bumpy", 5, 0.03, 0.5, 300, 20.0, even=even, control_ti=5.0)[0]
    path = tmp_path / ("even.toml" if even else "odd.toml")
    path.write_text(text)
    return path


def test_a_fast_pressure_control_compresses_the_pile_without_a_runaway(rodem_exe, tmp_path):
    # 3200 steps: past step 1593, where the odd pile's contact across the sheared faces reaches
    # the overlap guard (0.1 d).
    r = run_cli(rodem_exe, fast_control_scene(tmp_path, True), tmp_path / "even", {"simulation.duration": 0.0154})
    assert r.returncode == 0, r.stderr
    odd = run_cli(rodem_exe, fast_control_scene(tmp_path, False), tmp_path / "odd", {"simulation.duration": 0.0154})
    assert odd.returncode != 0 and "overlap" in odd.stderr


def test_a_continued_run_starts_from_the_state_it_continues(rodem_exe, tmp_path):
    # The slow preset continues earlier runs: a scene written from a run's end (its rods, box
    # height and image offset) starts at that run's pressure (frictionless rods continued at the
    # same I: no tangential springs to lose, velocities unscaled); with the offset left at zero
    # the rods across the sheared faces meet other images, and the start is refused or far off.
    src = tmp_path / "shear_runs" / "src"
    src.mkdir(parents=True)
    (src / "scene.toml").write_text(shear_study.scene("bumpy", 4, 0.1, 0.0, 100, 20.0)[0])
    r = run_cli(rodem_exe, src / "scene.toml", src / "out", {"simulation.duration": 0.03, "output.stress_every": 1})
    assert r.returncode == 0, r.stderr
    p_end = float((src / "out" / "stress.csv").read_text().splitlines()[-1].split(",")[7])
    assert p_end > 50.0  # (compressed: the rods touch, across the sheared faces too)

    def first_pressure(text, name):
        (tmp_path / f"{name}.toml").write_text(text)
        run = run_cli(rodem_exe, tmp_path / f"{name}.toml", tmp_path / name,
                      {"simulation.duration": 1e-4, "output.stress_every": 1})
        if run.returncode != 0:
            return None, run.stderr
        return float((tmp_path / name / "stress.csv").read_text().splitlines()[1].split(",")[7]), ""

    text, _, n_rods = shear_study.continued_scene(tmp_path, "bumpy", 0.1, 0.1, 0.0, 1.0, name="src")
    assert n_rods == len(shear_study.scene("bumpy", 4, 0.1, 0.0, 100, 20.0)[0].split("[[rod]]")) - 1
    p, err = first_pressure(text, "kept")
    assert p is not None, err
    assert abs(p / p_end - 1.0) < 1e-3, (p, p_end)  # (the damping sees v, not the predicted v)
    lost, err = first_pressure(re.sub(r"shear_offset = .*", "shear_offset = 0.0", text), "lost")
    assert lost is None or abs(lost / p_end - 1.0) > 0.3, (lost, p_end)

    # A run whose summary.json lacks the box and offset is continued from its last bodies.csv
    # rows: the unwrapped centres give the same height and offset (a row at the last step here;
    # frictional rods, of which some cross the sheared faces in this time; the same steps).
    steps = json.loads((src / "out" / "summary.json").read_text())["steps"]
    (tmp_path / "rows.toml").write_text(shear_study.scene("bumpy", 4, 0.1, 0.5, 100, 20.0)[0])
    rows_out = tmp_path / "rows"
    r = run_cli(rodem_exe, tmp_path / "rows.toml", rows_out, {"simulation.duration": 0.03, "output.every": steps})
    assert r.returncode == 0, r.stderr
    summary = json.loads((rows_out / "summary.json").read_text())
    assert summary["steps"] == steps
    rows, t_end, height, offset = shear_study.last_state(rows_out / "bodies.csv", summary["box_max"][0])
    assert t_end == summary["time"] and len(rows) == n_rods
    assert abs(height - (summary["box_max"][2] - summary["box_min"][2])) < 1e-12 * height
    assert abs(math.remainder(offset - summary["shear_offset"], summary["box_max"][0])) < 1e-12 * summary["box_max"][0]
