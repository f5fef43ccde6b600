# SPDX-License-Identifier: MIT
# `cmake --install` puts the module where an interpreter finds it with the prefix's dist-packages
# on its path, and the installed module runs a scene.
import os
import pathlib
import subprocess
import sys

import pytest


def test_installed_module_imports_and_runs(root, tmp_path):
    build, cmake = os.environ.get("RODEM_BUILD_DIR"), os.environ.get("RODEM_CMAKE", "cmake")
    if not build:
        pytest.skip("no RODEM_BUILD_DIR (set by CTest)")
    subprocess.run([cmake, "--install", build, "--prefix", str(tmp_path)], check=True, capture_output=True)
    found = list(tmp_path.glob("lib*/python3/dist-packages/rodem*.so"))
    assert len(found) == 1
    code = ("import rodem, sys; sim = rodem.Simulation(rodem.load_scene(sys.argv[1])); sim.step(10); "
            "print(rodem.__file__, sim.steps)")
    env = dict(os.environ, PYTHONPATH=str(found[0].parent))
    p = subprocess.run([sys.executable, "-c", code, str(root / "data" / "drop_bounce_2d.toml")], env=env,
                       capture_output=True, text=True, check=True)
    path, steps = p.stdout.split()
    assert pathlib.Path(path).parent == found[0].parent and steps == "10"
