# SPDX-License-Identifier: MIT
# Type stubs of the package rodem (the extension rodem._rodem): what editors and type checkers
# see. tests/python/test_package.py checks that they list every public name.
from os import PathLike
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike[str]]
_Overrides = Optional[Mapping[str, Any]]

class SceneError(ValueError):
    """A bad scene, override, checkpoint or output directory: `file:line: key: problem`."""

class SimulationError(RuntimeError):
    """A physics guard stopped the run (body, time, step, cause), or a finished simulation was asked to go on."""

class Scene:
    """A validated scene: rodem.load_scene(path), or Scene(tables) from the TOML tables as dicts."""
    def __init__(self, tables: Optional[Mapping[str, Any]] = None, *, overrides: _Overrides = None,
                 **tables_as_keywords: Any) -> None: ...
    @property
    def dimension(self) -> int:
        """2 or 3 (simulation.dimension)"""
    @property
    def duration(self) -> float:
        """simulation.duration [s]: the time run() steps to by default"""
    @property
    def toml(self) -> str:
        """the TOML text it was loaded from"""
    @property
    def file(self) -> str:
        """its file name in messages (<python> for a dict scene)"""
    @property
    def overrides(self) -> list[str]:
        """its overrides as `key=value` strings"""
    def with_overrides(self, overrides: Mapping[str, Any]) -> Scene:
        """the same scene with more overrides"""

def load_scene(path: _Path, overrides: _Overrides = None) -> Scene:
    """reads a TOML scene as `rodem run` does; overrides as `rodem run --set`"""

def to_toml(tables: Mapping[str, Any]) -> str:
    """the TOML text that Scene(tables) loads"""

def set_threads(n: int) -> None:
    """OpenMP threads of the force pass (default: OMP_NUM_THREADS if set, else 1)"""

class Simulation:
    """A scene's solver and run loop, 2D or 3D by the scene."""
    def __init__(self, scene: Union[Scene, _Path, Mapping[str, Any]], *, force: bool = False,
                 out_dir: Optional[_Path] = None, overwrite: bool = False, allow_unstable: bool = False) -> None: ...
    @staticmethod
    def load(path: _Path, scene: Union[Scene, _Path, Mapping[str, Any], None] = None, *,
             out_dir: Optional[_Path] = None, allow_unstable: bool = False, force: bool = False) -> Simulation:
        """continues from a checkpoint (sim.save, or rodem run's checkpoints/ with the scene given)"""
    @property
    def dimension(self) -> int:
        """2 or 3"""
    @property
    def time(self) -> float:
        """the simulated time [s]"""
    @property
    def dt(self) -> float:
        """the time step [s]"""
    @property
    def steps(self) -> int:
        """steps done since t = 0"""
    @property
    def n_bodies(self) -> int:
        """bodies now"""
    @property
    def scene(self) -> Scene:
        """the Scene it runs"""
    def steps_at(self, t: float) -> int:
        """the step of time t [s], as rodem run counts them"""
    def step(self, n: int = 1) -> None:
        """n steps, each followed by the run's phases; Ctrl-C raises KeyboardInterrupt between steps"""
    def run(self, until: Optional[float] = None, every: Optional[float] = None,
            callback: Optional[Callable[[Simulation], Optional[bool]]] = None) -> None:
        """steps to time until [s] (default: the scene's duration), calling callback(sim) every `every` [s]"""
    def save(self, path: _Path) -> None:
        """the checkpoint, and its scene in PATH.scene.json"""
    def add_rod(self, **keys: Any) -> int:
        """adds a rod (keys of a [[rod]] table); returns its id"""
    def remove_bodies(self, ids: Sequence[int]) -> None:
        """removes the bodies with these ids"""
    record_contacts: bool
    """whether the force passes list their contacts for contacts()"""
    def contacts(self) -> dict[str, npt.NDArray[Any]]:
        """the contacts that pushed in the last force pass, as a dict of arrays"""
    def kinetic_energy(self) -> float:
        """the kinetic energy [J]"""
    def linear_momentum(self) -> npt.NDArray[np.float64]:
        """the total linear momentum [kg m/s]"""
    def angular_momentum(self) -> Union[float, npt.NDArray[np.float64]]:
        """the total angular momentum [kg m^2/s] about the origin (a float in 2D)"""
    def write_vtk(self, dir: _Path) -> None:
        """one ParaView frame DIR/frame_NNNNNN.vtp, and DIR/rods.pvd"""
    def write_state(self, path: _Path) -> None:
        """final_state.csv of rodem run"""
    @property
    def counters(self) -> dict[str, Union[int, float]]:
        """inserted, dropped, discharged_count, discharged_mass [kg], in_hopper"""
    @property
    def discharge(self) -> dict[str, npt.NDArray[np.float64]]:
        """the rows of discharge.csv so far"""
    def finish(self, wall_seconds: float = 0.0) -> None:
        """writes the end-of-run files of rodem run into out_dir (once)"""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """centres [m], (n, dim)"""
    @property
    def velocities(self) -> npt.NDArray[np.float64]:
        """centre velocities [m/s], (n, dim)"""
    @property
    def axes(self) -> npt.NDArray[np.float64]:
        """unit axes, (n, dim)"""
    @property
    def angular_velocities(self) -> npt.NDArray[np.float64]:
        """angular velocities [rad/s], (n,) in 2D, (n, 3) in 3D"""
    @property
    def angular_momenta(self) -> npt.NDArray[np.float64]:
        """angular momenta [kg m^2/s], (n,) in 2D, (n, 3) in 3D"""
    @property
    def forces(self) -> npt.NDArray[np.float64]:
        """total forces [N] of the last force pass, (n, dim)"""
    @property
    def torques(self) -> npt.NDArray[np.float64]:
        """total torques [N m] of the last force pass"""
    @property
    def masses(self) -> npt.NDArray[np.float64]:
        """masses [kg], (n,)"""
    @property
    def inertias(self) -> npt.NDArray[np.float64]:
        """principal moments of inertia [kg m^2]"""
    @property
    def ids(self) -> npt.NDArray[np.int32]:
        """body ids, (n,)"""
    @property
    def sphere_positions(self) -> npt.NDArray[np.float64]:
        """sphere centres [m], (m, dim)"""
    @property
    def sphere_radii(self) -> npt.NDArray[np.float64]:
        """sphere radii [m], (m,)"""
    @property
    def sphere_bodies(self) -> npt.NDArray[np.int32]:
        """each sphere's body (storage index), (m,)"""
    def set_positions(self, x: npt.ArrayLike) -> None:
        """sets every centre [m] (storage order)"""
    def set_velocities(self, v: npt.ArrayLike) -> None:
        """sets every centre velocity [m/s] (storage order)"""
