# SPDX-License-Identifier: MIT
# Stepping from Python is `rodem run`: step(n) and run() give its final_state.csv byte for byte,
# checkpoints round-trip (Python's and the command line's), the outputs match, guards raise.
import numpy as np
import pytest
import rodem
from conftest import HOPPER_SETS, run_cli


@pytest.mark.parametrize("name,sets", [("drop_bounce_2d", {}), ("drop_bounce_3d", {}), ("hopper_2d", HOPPER_SETS)])
def test_step_equals_rodem_run(root, tmp_path, rodem_exe, name, sets):
    scene_path = root / "data" / f"{name}.toml"
    p = run_cli(rodem_exe, scene_path, tmp_path / "cli", sets)
    assert p.returncode == 0, p.stderr
    scene = rodem.load_scene(scene_path, overrides=sets)
    sim = rodem.Simulation(scene)
    n = sim.steps_at(scene.duration)
    first = n // 3
    sim.step(first)
    sim.step(n - first)
    sim.write_state(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli" / "final_state.csv").read_bytes()
    if sets:
        assert sim.counters["discharged_count"] > 0 and sim.counters["inserted"] > 0


def test_outputs_equal_rodem_run(root, tmp_path, rodem_exe):
    scene_path = root / "data" / "hopper_2d.toml"
    assert run_cli(rodem_exe, scene_path, tmp_path / "cli", HOPPER_SETS).returncode == 0
    sim = rodem.Simulation(rodem.load_scene(scene_path, overrides=HOPPER_SETS), out_dir=tmp_path / "py")
    sim.run(every=0.01, callback=lambda s: None)
    sim.finish()
    for f in ("final_state.csv", "discharge.csv", "orientation.csv", "walls.csv", "rods.pvd"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    d = sim.discharge
    rows = np.loadtxt(tmp_path / "cli" / "discharge.csv", delimiter=",", skiprows=1)
    assert np.array_equal(d["t"], rows[:, 0]) and np.array_equal(d["discharged_mass"], rows[:, 1])


# Checkpoints after the pour (the lists of a checkpoint taken while a source pours fail the
# loader's block check, in rodem run --restart as here).
CKPT_SETS = dict(HOPPER_SETS, **{"source.0.stop": 0.015})


def test_checkpoint_round_trip(root, tmp_path):
    scene = rodem.load_scene(root / "data" / "hopper_2d.toml", overrides=CKPT_SETS)
    a = rodem.Simulation(scene)
    a.run(until=0.02)
    a.save(tmp_path / "a.ckpt")
    a.run(until=0.04)
    b = rodem.Simulation.load(tmp_path / "a.ckpt", scene)
    c = rodem.Simulation.load(tmp_path / "a.ckpt")  # the scene from a.ckpt.scene.json
    assert b.time == pytest.approx(0.02, abs=b.dt) and c.time == b.time and c.scene.overrides == scene.overrides
    b.run(until=0.04)
    c.run(until=0.04)
    for field in ("ids", "positions", "velocities", "angular_velocities"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
        assert np.array_equal(getattr(a, field), getattr(c, field)), field
    assert a.counters == b.counters == c.counters
    # A scene that differs in what a checkpoint fixes is refused, as rodem run --restart does.
    with pytest.raises(rodem.SceneError, match="differs"):
        rodem.Simulation.load(tmp_path / "a.ckpt", scene.with_overrides({"source.0.seed": 7}))


def test_cli_checkpoint_continues_in_python(root, tmp_path, rodem_exe):
    scene_path = root / "data" / "hopper_2d.toml"
    sets = dict(CKPT_SETS, **{"output.checkpoint_every": 0.02})
    assert run_cli(rodem_exe, scene_path, tmp_path / "cli", sets).returncode == 0
    ckpt = sorted((tmp_path / "cli" / "checkpoints").glob("t_*.ckpt"))[0]
    with pytest.raises(rodem.SceneError, match="pass the checkpoint's scene"):
        rodem.Simulation.load(ckpt)
    sim = rodem.Simulation.load(ckpt, rodem.load_scene(scene_path, overrides=sets))
    sim.run()
    sim.write_state(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli" / "final_state.csv").read_bytes()


def test_guard_raises_simulation_error(root):
    sim = rodem.Simulation(rodem.load_scene(root / "data" / "drop_bounce_3d.toml"))
    x = np.array(sim.positions)
    x[0, 2] = 0.0  # the rod's centre on the wall: its lower spheres deep in it
    sim.set_positions(x)
    with pytest.raises(rodem.SimulationError, match=r"body 0 at t = .* s"):
        sim.step(10)


def test_add_and_remove_bodies(root):
    sim = rodem.Simulation(rodem.load_scene(root / "data" / "drop_bounce_3d.toml"))
    new = sim.add_rod(material="glass", diameter=1e-3, spheres=3, spacing=0.5e-3, position=[0.01, 0.0, 0.005])
    assert new == 1 and sim.n_bodies == 2 and list(sim.ids) == [0, 1]
    with pytest.raises(rodem.SceneError, match="rod"):
        sim.add_rod(material="no such material", diameter=1e-3, position=[0.02, 0.0, 0.005])
    sim.step(5)
    sim.remove_bodies([0])
    assert list(sim.ids) == [1]
    with pytest.raises(ValueError, match="no body with id 0"):
        sim.remove_bodies([0])


def test_energy_and_momentum(root):
    sim = rodem.Simulation(rodem.load_scene(root / "data" / "drop_bounce_3d.toml"))
    m = sim.masses[0]
    assert sim.kinetic_energy() == pytest.approx(0.5 * m * 4.0)
    assert np.allclose(sim.linear_momentum(), [0.0, 0.0, -2.0 * m])


@pytest.mark.parametrize("dim", [2, 3])
def test_contacts_hold_the_forces_the_bodies_get(root, dim):
    sim = rodem.Simulation(rodem.load_scene(root / "data" / f"drop_bounce_{dim}d.toml"))
    with pytest.raises(RuntimeError, match="record_contacts"):
        sim.contacts()
    sim.record_contacts = True
    with pytest.raises(RuntimeError, match="step first"):
        sim.contacts()
    sim.run(until=1.2e-5)  # during the contact with the floor (no gravity in the scene)
    c = sim.contacts()
    n = len(c["overlap"])
    assert n >= 1
    assert (c["body_j"] == -1).all() and (c["wall"] == 0).all() and (c["sphere_j"] == -1).all()
    assert (c["body_i"] == sim.ids[0]).all()
    for key in ("point", "normal", "normal_force", "tangential_force"):
        assert c[key].shape == (n, dim)
    # The force on the wall points into it (down); the body gets the opposite: its total force.
    assert (np.einsum("ij,ij->i", c["normal_force"], c["normal"]) > 0).all()
    total = -(c["normal_force"] + c["tangential_force"]).sum(axis=0)
    assert np.allclose(total, sim.forces[0], rtol=1e-12, atol=0)
    assert not c["tangential_force"].any()  # frictionless
    assert (c["overlap"] > -1e-6).all()
    sim.run(until=1e-4)  # free flight after the bounce
    assert len(sim.contacts()["overlap"]) == 0


def test_write_vtk_is_the_cli_frame(root, tmp_path, rodem_exe):
    scene_path = root / "data" / "drop_bounce_3d.toml"
    sets = {"output.vtk_every": 5e-5}
    assert run_cli(rodem_exe, scene_path, tmp_path / "cli", sets).returncode == 0
    sim = rodem.Simulation(rodem.load_scene(scene_path, overrides=sets))
    sim.write_vtk(tmp_path / "py")
    sim.run(until=5e-5)
    sim.write_vtk(tmp_path / "py")
    for k in range(2):
        name = f"frame_{k:06d}.vtp"
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / "vtk" / name).read_bytes(), name
    pvd = (tmp_path / "py" / "rods.pvd").read_text()
    assert pvd.count("<DataSet") == 2 and 'file="frame_000001.vtp"' in pvd
