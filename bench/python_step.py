# SPDX-License-Identifier: MIT
"""Timings of the Python module (bench/bench_python.sh runs them).

  python_step.py silo SCENE CKPT END_T STEPS OUT [--set k=v ...]   # step(STEPS) from the checkpoint
  python_step.py step1 SCENE CKPT END_T STEPS [--set k=v ...]      # step(1) x STEPS vs step(STEPS)
  python_step.py record SCENE CKPT END_T STEPS [--set k=v ...]     # step(STEPS), record_contacts off vs on
  python_step.py views N                                           # a view of N bodies
Each prints one line `key=value ...`."""
import statistics
import sys
import time

import numpy as np
import rodem


def overrides(args):
    o = {}
    for a, kv in zip(args[::2], args[1::2]):
        assert a == "--set"
        k, v = kv.split("=", 1)
        o[k] = eval(v, {}, {})  # numbers and lists, as the script writes them
    return o


def load(scene, ckpt, end_t, sets):
    s = rodem.load_scene(scene, overrides=dict(overrides(sets), **{"simulation.duration": float(end_t),
                                                                  "output.checkpoint_every": 0.0}))
    return rodem.Simulation.load(ckpt, s, allow_unstable=True)  # (as bench_silo.sh's runs)


def silo(scene, ckpt, end_t, steps, out, *sets):
    sim = load(scene, ckpt, end_t, sets)
    t0 = time.perf_counter()
    sim.step(int(steps))
    wall = time.perf_counter() - t0
    sim.write_state(out)
    print(f"step_s={wall:.6f} steps={steps} bodies={sim.n_bodies}")


def step1(scene, ckpt, end_t, steps, *sets):
    n = int(steps)
    a, b = load(scene, ckpt, end_t, sets), load(scene, ckpt, end_t, sets)
    t0, c0 = time.perf_counter(), time.process_time()
    a.step(n)
    chunk, chunk_cpu = time.perf_counter() - t0, time.process_time() - c0
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        b.step(1)
    loop, loop_cpu = time.perf_counter() - t0, time.process_time() - c0
    same = np.array_equal(a.positions, b.positions) and np.array_equal(a.ids, b.ids)
    print(f"chunk_s={chunk:.6f} loop_s={loop:.6f} chunk_cpu={chunk_cpu:.6f} loop_cpu={loop_cpu:.6f} steps={n} "
          f"per_call_extra_us={1e6 * (loop - chunk) / n:.2f} same_state={same}")


def record(scene, ckpt, end_t, steps, *sets):
    """step(STEPS) from the checkpoint with record_contacts off and on, alternating, 3 times each."""
    n = int(steps)
    times = {False: [], True: []}
    for _ in range(3):
        for on in (False, True):
            sim = load(scene, ckpt, end_t, sets)
            sim.record_contacts = on
            t0 = time.perf_counter()
            sim.step(n)
            times[on].append(time.perf_counter() - t0)
            if on:
                contacts = len(sim.contacts()["overlap"])
    ratios = [b / a for a, b in zip(times[False], times[True])]
    print(f"off_s={statistics.median(times[False]):.4f} on_s={statistics.median(times[True]):.4f} "
          f"on_over_off={statistics.median(ratios):.4f} contacts={contacts} steps={n}")


def views(n):
    n = int(n)
    side = int(np.ceil(n ** (1 / 3)))
    k = np.arange(n)
    pos = np.stack([k % side, k // side % side, k // side // side], axis=1) * 3e-3 + 1e-3
    scene = {"simulation": {"dimension": 3, "duration": 1e-3, "time_step": 1e-5, "gravity": [0.0, 0.0, 0.0]},
             "material": [{"name": "m", "density": 2500.0, "contact": "linear", "stiffness": 1e3, "restitution": 0.5}],
             "rod": [{"material": "m", "diameter": 1e-3, "spheres": 1, "position": p} for p in pos.tolist()]}
    t0 = time.perf_counter()
    sim = rodem.Simulation(scene)
    build = time.perf_counter() - t0
    def timed(f, reps=200):
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            f()
            ts.append(time.perf_counter() - t0)
        return statistics.median(ts)
    view = timed(lambda: sim.positions)
    copy = timed(lambda: np.array(sim.positions))
    keep = sim.positions  # a live view: each step call copies the field twice (docs/python.md)
    pinned = timed(lambda: sim.step(1), 20)
    del keep
    free = timed(lambda: sim.step(1), 20)
    print(f"bodies={sim.n_bodies} view_ms={1e3 * view:.4f} copy_ms={1e3 * copy:.4f} step1_ms={1e3 * free:.3f} "
          f"step1_with_live_view_ms={1e3 * pinned:.3f} build_s={build:.1f}")


if __name__ == "__main__":
    {"silo": silo, "step1": step1, "record": record, "views": views}[sys.argv[1]](*sys.argv[2:])
