# SPDX-License-Identifier: MIT
# Scenes from Python: a TOML file and the same tables as dicts give the same state bit for bit;
# bad scenes raise rodem.SceneError with the command line's `file:line: key: problem` text.
import tomllib

import numpy as np
import pytest
import rodem
from conftest import HOPPER_SETS, run_cli


@pytest.mark.parametrize("name", ["drop_bounce_2d", "drop_bounce_3d", "hopper_2d"])
def test_toml_and_dict_give_the_same_state(root, tmp_path, name):
    path = root / "data" / f"{name}.toml"
    sets = HOPPER_SETS if name.startswith("hopper") else {}
    with open(path, "rb") as f:
        tables = tomllib.load(f)
    from_file = rodem.Simulation(rodem.load_scene(path, overrides=sets))
    from_dict = rodem.Simulation(rodem.Scene(tables, overrides=sets))
    assert from_dict.scene.file == "<python>"
    for sim in (from_file, from_dict):
        sim.run(until=min(sim.scene.duration, 2e-5 if name.startswith("drop") else 0.02))
    assert from_file.steps == from_dict.steps > 0
    for field in ("ids", "positions", "velocities", "axes", "angular_velocities", "forces", "torques"):
        assert np.array_equal(getattr(from_file, field), getattr(from_dict, field)), field
    from_file.write_state(tmp_path / "a.csv")
    from_dict.write_state(tmp_path / "b.csv")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def test_keyword_tables_and_dimension(root):
    with open(root / "data" / "drop_bounce_2d.toml", "rb") as f:
        tables = tomllib.load(f)
    scene = rodem.Scene(**tables)
    assert scene.dimension == 2 and "[simulation]" in scene.toml
    assert rodem.Simulation(scene).dimension == 2


def cli_message(exe, scene_path, out, overrides=()):
    p = run_cli(exe, scene_path, out, overrides)
    assert p.returncode == 2
    return p.stderr.strip()


def test_file_errors_are_the_cli_text(root, tmp_path, rodem_exe):
    bad = tmp_path / "bad.toml"
    text = (root / "data" / "drop_bounce_3d.toml").read_text().replace("restitution = 0.8", "restitution = 1.8")
    bad.write_text(text)
    with pytest.raises(rodem.SceneError) as e:
        rodem.load_scene(bad)
    assert str(e.value) == cli_message(rodem_exe, bad, tmp_path / "o1")
    assert str(e.value).startswith(f"{bad}:") and ": material[0].restitution: " in str(e.value)
    # An override has no line: it is named as --set KEY=VALUE, as on the command line.
    sets = {"simulation.duration": -1.0}
    with pytest.raises(rodem.SceneError) as e:
        rodem.load_scene(root / "data" / "drop_bounce_3d.toml", overrides=sets)
    assert str(e.value) == cli_message(rodem_exe, root / "data" / "drop_bounce_3d.toml", tmp_path / "o2", sets)


def test_dict_errors_name_python_and_the_key(root):
    with open(root / "data" / "drop_bounce_3d.toml", "rb") as f:
        tables = tomllib.load(f)
    tables["material"][0]["restitution"] = 1.8
    with pytest.raises(rodem.SceneError, match=r"^<python>:\d+: material\[0\]\.restitution: "):
        rodem.Scene(tables)
    tables["material"][0]["restitution"] = 0.8
    tables["simulation"]["no_such_key"] = 1
    with pytest.raises(rodem.SceneError, match=r"^<python>:\d+: simulation\.no_such_key: "):
        rodem.Scene(tables)
    del tables["simulation"]["no_such_key"]
    tables["rod"][0]["position"] = object()
    with pytest.raises(rodem.SceneError, match=r"^<python>: rod\[0\]\.position: a value of type object is not"):
        rodem.Scene(tables)
    # The line in the message is the line of the TOML text the tables became (rodem.to_toml).
    tables["rod"][0]["position"] = [0.0, 0.0]
    with pytest.raises(rodem.SceneError, match=r"^<python>:\d+: rod\[0\]\.position: ") as e:
        rodem.Scene(tables)
    line = int(str(e.value).split(":")[1])
    assert rodem.to_toml(tables).splitlines()[line - 1].strip().startswith("position")


def test_refusals_before_step_one(root):
    # Two rods in one place: refused as rodem run refuses it (overlap at the start).
    with open(root / "data" / "drop_bounce_3d.toml", "rb") as f:
        tables = tomllib.load(f)
    tables["rod"].append(dict(tables["rod"][0]))
    with pytest.raises(rodem.SceneError, match="overlap"):
        rodem.Simulation(tables)
