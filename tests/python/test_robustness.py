# SPDX-License-Identifier: MIT
# The module never crashes or hangs: each case runs in a child interpreter, which must end by
# itself (no signal: returncode >= 0) within a time limit, with the Python exception asked for.
# Ctrl-C (SIGINT) stops run() and step() between steps with KeyboardInterrupt, and stepping goes on.
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

PRELUDE = textwrap.dedent("""\
    import os, signal, sys
    # (a child started from a shell in the background ignores SIGINT: take it as an interactive Python does)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import rodem
    SCENE = sys.argv[1]
    def expect(exc, f, *args, **kw):
        try:
            f(*args, **kw)
        except exc as e:
            print(type(e).__name__ + ":", e)
            return e
        raise SystemExit(f"no {exc.__name__} from {f.__name__}")
    """)


# The children run in a scratch directory: a relative PYTHONPATH made absolute.
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(os.path.abspath(p) for p in
                                                  os.environ.get("PYTHONPATH", "").split(os.pathsep) if p))


def child(root, tmp_path, body, timeout=60):
    """Runs PRELUDE + body in a child interpreter in tmp_path; asserts it ended by itself with 0."""
    p = subprocess.run([sys.executable, "-c", PRELUDE + textwrap.dedent(body), str(root / "data" / "drop_bounce_2d.toml")],
                       cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=timeout)
    assert p.returncode >= 0, f"killed by signal {-p.returncode}: {p.stderr}"
    assert p.returncode == 0, p.stdout + p.stderr
    return p.stdout


def test_finish_twice_is_a_no_op(root, tmp_path):
    out = child(root, tmp_path, """
        s = rodem.Simulation(SCENE, out_dir="x")
        s.finish()
        before = {f: os.path.getmtime(os.path.join("x", f)) for f in os.listdir("x")}
        s.finish()
        assert before == {f: os.path.getmtime(os.path.join("x", f)) for f in os.listdir("x")}
        assert os.path.isfile("x/bodies.csv") and not os.path.exists("x/bodies.csv.partial")
        print("ok")
        """)
    assert out.strip() == "ok"


def test_step_run_and_save_after_finish_raise(root, tmp_path):
    out = child(root, tmp_path, """
        s = rodem.Simulation(SCENE, out_dir="x")
        s.run()
        s.finish()
        n = s.steps
        expect(rodem.SimulationError, s.step, 200)   # (a bodies.csv row would come due)
        expect(rodem.SimulationError, s.run, until=2 * s.time)
        expect(rodem.SimulationError, s.save, "c.ckpt")
        assert s.steps == n and not os.path.exists("c.ckpt") and not os.path.exists("c.ckpt.scene.json")
        s.write_state("state.csv")   # (a finished simulation can still be looked at)
        """)
    assert out.count("SimulationError: ") == 3 and "finish()" in out


def test_finish_without_out_dir_raises(root, tmp_path):
    out = child(root, tmp_path, """
        expect(rodem.SimulationError, rodem.Simulation(SCENE).finish)
        """)
    assert "no out_dir" in out


@pytest.mark.parametrize("until", ["float('nan')", "float('inf')", "-float('inf')", "1e300"])
def test_run_until_not_finite_or_too_far_raises(root, tmp_path, until):
    out = child(root, tmp_path, f"""
        s = rodem.Simulation(SCENE)
        expect(ValueError, s.run, until={until})
        expect(ValueError, s.run, until=1e-4, every={until})
        assert s.steps == 0
        """, timeout=30)
    assert out.count("ValueError: ") == 2


def test_run_until_before_now_raises(root, tmp_path):
    out = child(root, tmp_path, """
        s = rodem.Simulation(SCENE)
        s.step(100)
        expect(ValueError, s.run, until=s.time / 2)
        expect(ValueError, s.run, every=0.0)
        expect(ValueError, s.steps_at, float("nan"))
        s.run(until=s.time)     # (now: nothing to do)
        assert s.steps == 100
        """)
    assert "before the current time" in out


@pytest.mark.parametrize("value", ["10**30", "-10**30", "2**40", "float('nan')", "'\\udc80'", "{1, 2}", "object()",
                                   "b'abc'", "loop", "None"])
def test_bad_dict_values_raise_scene_error(root, tmp_path, value):
    out = child(root, tmp_path, f"""
        import tomllib
        loop = []
        loop.append(loop)
        with open(SCENE, "rb") as f:
            tables = tomllib.load(f)
        good = rodem.Scene(tables)
        tables["rod"][0]["spheres"] = {value}
        expect(rodem.SceneError, rodem.Scene, tables)
        expect(rodem.SceneError, rodem.Simulation, tables)
        expect(rodem.SceneError, good.with_overrides, {{"rod.0.spheres": {value}}})
        if {value!r} != "2**40":   # (a velocity of 2**40 m/s is a number)
            expect(rodem.SceneError, good.with_overrides, {{"rod.0.velocity": [0.0, {value}]}})
        """)
    assert out.count("SceneError: ") == (3 if value == "2**40" else 4), out


def test_bad_tables_and_overrides_raise_scene_error(root, tmp_path):
    out = child(root, tmp_path, """
        expect(rodem.SceneError, rodem.Scene, [1, 2])
        expect(rodem.SceneError, rodem.to_toml, "simulation")
        expect(rodem.SceneError, rodem.load_scene, SCENE, overrides=["simulation.duration=1"])
        expect(rodem.SceneError, rodem.Scene, {"simulation": {1: 2}})
        """)
    assert out.count("SceneError: ") == 4


def test_failed_writes_raise_os_error_and_leave_nothing(root, tmp_path):
    out = child(root, tmp_path, """
        s = rodem.Simulation(SCENE)
        os.mkdir("d")
        open("f", "w").close()
        e = expect(IsADirectoryError, s.save, "d")
        assert e.filename == "d"
        expect(IsADirectoryError, s.write_state, "d")
        expect(OSError, s.save, "f/c.ckpt")          # (a file where a directory should be)
        expect(OSError, s.write_state, "f/state.csv")
        expect(OSError, s.write_state, "nowhere/state.csv")
        expect(OSError, s.write_vtk, "f")
        os.mkdir("ck.ckpt.scene.json")                # (the scene beside the checkpoint cannot be written)
        expect(IsADirectoryError, s.save, "ck.ckpt")
        assert sorted(os.listdir(".")) == ["ck.ckpt.scene.json", "d", "f"], os.listdir(".")
        assert os.listdir("d") == [] and os.listdir("ck.ckpt.scene.json") == []
        s.save("c.ckpt")                              # (and it still saves where it can)
        assert os.path.isfile("c.ckpt") and os.path.isfile("c.ckpt.scene.json")
        """)
    assert out.count("Error: ") == 7


def test_out_dir_parents_are_created(root, tmp_path):
    child(root, tmp_path, """
        s = rodem.Simulation(SCENE, out_dir="a/b/c")
        s.run()
        s.finish()
        assert os.path.isfile("a/b/c/final_state.csv")
        """)


@pytest.mark.parametrize("call", ["s.step(10**12)", "s.run(until=1e3)", "s.run(until=1e3, every=1e-3, callback=lambda s: None)"])
def test_sigint_stops_between_steps_and_stepping_goes_on(root, tmp_path, call):
    code = PRELUDE + textwrap.dedent(f"""
        import numpy as np
        s = rodem.Simulation(SCENE)
        x = s.positions           # (a live view, pinned during the steps)
        try:
            print("ready", flush=True)
            {call}
            raise SystemExit("not interrupted")
        except KeyboardInterrupt:
            n = s.steps
        assert n > 0
        assert np.array_equal(x, s.positions) and np.isfinite(x).all()
        s.step(5)
        assert s.steps == n + 5
        print("continued", n, flush=True)
        """)
    p = subprocess.Popen([sys.executable, "-c", code, str(root / "data" / "drop_bounce_2d.toml")], cwd=tmp_path,
                         env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode >= 0, f"killed by signal {-p.returncode}: {err}"
    assert p.returncode == 0 and out.startswith("continued"), out + err
