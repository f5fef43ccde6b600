# SPDX-License-Identifier: MIT
# The state as NumPy arrays: read-only views that track the solver, keep the simulation alive,
# and stay valid (detached) when bodies are added or removed; setters.
import gc
import weakref

import numpy as np
import pytest
import rodem
from conftest import HOPPER_SETS


@pytest.fixture
def drop(root):
    return rodem.Simulation(rodem.load_scene(root / "data" / "drop_bounce_3d.toml"))


def test_views_track_the_solver(drop):
    x, v = drop.positions, drop.velocities
    assert x.shape == (1, 3) and not x.flags.writeable and not x.flags.owndata
    with pytest.raises(ValueError):
        x[0, 0] = 1.0
    x0 = x.copy()
    drop.step(20)
    assert not np.array_equal(x, x0)
    assert np.array_equal(x, drop.positions) and np.array_equal(v, drop.velocities)
    assert x[0, 2] == pytest.approx(x0[0, 2] - 2.0 * drop.time, rel=1e-9)


def test_views_keep_the_simulation_alive(root):
    drop = rodem.Simulation(rodem.load_scene(root / "data" / "drop_bounce_3d.toml"))
    x = drop.positions
    ref = weakref.ref(drop)
    del drop
    gc.collect()
    assert ref() is not None
    assert x[0, 2] > 0.0
    del x
    gc.collect()
    assert ref() is None


def test_views_detach_when_bodies_come_and_go(root):
    sim = rodem.Simulation(rodem.load_scene(root / "data" / "hopper_2d.toml", overrides=HOPPER_SETS))
    x = sim.positions
    n, before = len(x), x.copy()
    sim.run(until=0.01)  # rods poured: the body count changes
    assert sim.n_bodies != n and len(x) == n and np.array_equal(x, before)
    assert len(sim.positions) == sim.n_bodies == len(sim.ids)


def test_shapes_2d(root):
    sim = rodem.Simulation(rodem.load_scene(root / "data" / "drop_bounce_2d.toml"))
    assert sim.positions.shape == (1, 2) and sim.angular_velocities.shape == (1,)
    assert sim.inertias.shape == (1,) and sim.ids.dtype == np.int32
    assert sim.sphere_positions.shape == (21, 2) and (sim.sphere_bodies == 0).all()


def test_setters(drop):
    v = np.array(drop.velocities)
    v[0] = [0.0, 0.0, -1.0]
    drop.set_velocities(v)
    assert np.array_equal(drop.velocities, v)
    x = np.array(drop.positions)
    x[0, 0] += 0.01  # beyond the half skin: the lists are rebuilt at the next step
    drop.set_positions(x)
    assert drop.sphere_positions[:, 0].mean() == pytest.approx(x[0, 0])
    drop.step(1)
    assert drop.positions[0, 0] == x[0, 0] and drop.positions[0, 2] == pytest.approx(x[0, 2] - drop.dt)
    with pytest.raises(ValueError, match="shape"):
        drop.set_velocities(np.zeros((2, 3)))


def test_views_track_across_renumbering():
    # 448 rods of 11 spheres (4928 spheres: renumbered in cell order every tenth neighbour build),
    # listed in shuffled order and moving apart at random: storage order changes while they fly.
    rng = np.random.default_rng(5)
    cells = [(i, j, k) for i in range(8) for j in range(8) for k in range(7)]
    rods = [{"material": "m", "diameter": 1e-3, "spheres": 11, "spacing": 0.5e-3, "axis": [1.0, 0.0, 0.0],
             "position": [12e-3 * i, 6e-3 * j, 6e-3 * k], "velocity": rng.uniform(-0.5, 0.5, 3).tolist()}
            for i, j, k in (cells[n] for n in rng.permutation(len(cells)))]
    sim = rodem.Simulation({"simulation": {"dimension": 3, "duration": 2e-3, "gravity": [0.0, 0.0, 0.0]},
                            "material": [{"name": "m", "density": 2500.0, "contact": "linear", "stiffness": 1e3,
                                          "restitution": 0.5}], "rod": rods})
    ids, x = sim.ids, sim.positions
    before = ids.copy()
    sim.run()
    assert not np.array_equal(ids, before)  # renumbered ...
    assert np.array_equal(ids, sim.ids) and np.array_equal(x, sim.positions)  # ... and the views followed
    assert sorted(ids) == list(range(len(rods)))
