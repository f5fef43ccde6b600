# SPDX-License-Identifier: MIT
"""rodem: DEM of superposed rigid rods, 2D and 3D (docs/python.md).

Scenes from TOML files or dicts, validated as the command line validates them
(``load_scene``, ``Scene``); a ``Simulation`` stepped from Python with the state as
NumPy arrays; the command line's output files and checkpoints.
"""
from ._rodem import (Scene, SceneError, Simulation, SimulationError, __version__, load_scene, set_threads,
                     to_toml)

__all__ = ["Scene", "SceneError", "Simulation", "SimulationError", "load_scene", "set_threads", "to_toml",
           "__version__"]

