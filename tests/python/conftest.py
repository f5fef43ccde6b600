# SPDX-License-Identifier: MIT
# Shared fixtures of the Python tests: the rodem binary (RODEM_EXE, set by CTest), the
# repository root, and small scenes (a drop-and-bounce, a short pour into a 2D hopper with a sink).
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

# A short 2D pour whose sink (just under the pouring box) removes rods as they fall: sources,
# sink and statistics in 0.05 s.
HOPPER_SETS = {"simulation.duration": 0.05, "simulation.sink": 0.06, "source.0.rate": 2000.0,
               "source.0.stop": 0.04, "output.stats_every": 0.005}


@pytest.fixture
def root():
    return ROOT


@pytest.fixture
def rodem_exe():
    exe = os.environ.get("RODEM_EXE", str(ROOT / "build" / "rodem"))
    if not os.path.exists(exe):
        pytest.skip("no rodem binary (RODEM_EXE)")
    return exe


def set_args(overrides):
    """`rodem run --set` arguments of an overrides dict."""
    args = []
    for k, v in overrides.items():
        args += ["--set", f"{k}={v!r}" if not isinstance(v, list) else f"{k}={v}"]
    return args


def run_cli(exe, scene, out, overrides=(), extra=()):
    """`rodem run` into `out`; returns the completed process."""
    cmd = [exe, "run", str(scene), "--out", str(out), "--quiet", "--threads", "1", *set_args(dict(overrides)), *extra]
    return subprocess.run(cmd, capture_output=True, text=True)
