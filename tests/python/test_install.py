# SPDX-License-Identifier: MIT
# `cmake --install` puts the package rodem/ (extension, __init__.py, stubs, py.typed) into
# PREFIX/RODEM_PYTHON_INSTALL_DIR, where the interpreter finds it under its own prefix, and the
# installed package, imported from a scratch prefix, runs a scene.
import os
import pathlib
import subprocess
import sys
import sysconfig

import pytest


def install_dir(prefix):
    rel = os.environ.get("RODEM_PYTHON_INSTALL_DIR")
    if rel:
        return prefix / rel
    found = list(prefix.glob("lib*/python3*/*-packages/rodem/__init__.py"))
    assert len(found) == 1, found
    return found[0].parents[1]


def test_installed_package_imports_and_runs(root, tmp_path):
    build, cmake = os.environ.get("RODEM_BUILD_DIR"), os.environ.get("RODEM_CMAKE", "cmake")
    if not build:
        pytest.skip("no RODEM_BUILD_DIR (set by CTest)")
    subprocess.run([cmake, "--install", build, "--prefix", str(tmp_path)], check=True, capture_output=True)
    site = install_dir(tmp_path)
    pkg = site / "rodem"
    assert {"__init__.py", "__init__.pyi", "py.typed"} <= {p.name for p in pkg.iterdir()}
    assert len(list(pkg.glob("_rodem*.so"))) == 1
    code = ("import rodem, sys; sim = rodem.Simulation(rodem.load_scene(sys.argv[1])); sim.step(10); "
            "print(rodem.__file__, rodem.__version__, sim.steps)")
    env = dict(os.environ, PYTHONPATH=str(site))
    p = subprocess.run([sys.executable, "-c", code, str(root / "data" / "drop_bounce_2d.toml")], env=env,
                       cwd=tmp_path, capture_output=True, text=True, check=True)
    path, version, steps = p.stdout.split()
    assert pathlib.Path(path).parent == pkg and version and steps == "10"


def test_install_dir_is_on_the_interpreters_path_under_its_prefix():
    rel = os.environ.get("RODEM_PYTHON_INSTALL_DIR")
    if not rel:
        pytest.skip("no RODEM_PYTHON_INSTALL_DIR (set by CTest)")
    # Debian's interpreter installs under /usr/local (its posix_local scheme); others under sys.prefix.
    prefix = "/usr/local" if sysconfig.get_default_scheme() == "posix_local" else sys.prefix
    p = subprocess.run([sys.executable, "-c", "import sys; print('\\n'.join(sys.path))"],
                       env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"}, capture_output=True, text=True,
                       check=True)
    assert os.path.join(prefix, rel) in p.stdout.splitlines()
