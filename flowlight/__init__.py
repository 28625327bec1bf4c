"""flowlight: cheap and dirty irradiance volumes, light that flows through a grid.

A teaching simulator of Rune Vendler's iterative light flow, with one model contract
(DESIGN.md) and several engines that compute it: the numpy reference, OpenCL kernels
and moderngl fragment shaders.
"""

from flowlight.model.config import FlowConfig, neighbourhood
from flowlight.model.errors import FlowlightError, NotConvergentError
from flowlight.model.scene import Scene
from flowlight.backends import available, get_backend, backend_names

from flowlight.version import __version__

__all__ = [
    "FlowConfig",
    "FlowlightError",
    "NotConvergentError",
    "Scene",
    "get_backend",
    "backend_names",
    "available",
    "neighbourhood",
]

from flowlight.solve.simulation import RunResult, Simulation  # noqa: E402
from flowlight.model.steady import check_convergent, steady_state  # noqa: E402
from flowlight.io.scenefiles import load_scene, save_scene, save_light, load_light  # noqa: E402
from flowlight.io.builtins import builtin_scene  # noqa: E402
from flowlight.model.volume import LightVolume  # noqa: E402
from flowlight.backends.models import LpvModel  # noqa: E402
from flowlight.model.display import register_drawer  # noqa: E402
from flowlight.io.notebook import draw_picture  # noqa: E402

register_drawer(draw_picture)  # how Scene, Simulation and LightVolume draw in a notebook (model/display.py)

__all__ += [
    "Simulation",
    "RunResult",
    "steady_state",
    "check_convergent",
    "load_scene",
    "save_scene",
    "save_light",
    "load_light",
    "builtin_scene",
    "LightVolume",
    "LpvModel",
]

from flowlight.light.sampling import sample  # noqa: E402
from flowlight.light.readout import sample_simulation  # noqa: E402

__all__ += ["sample", "sample_simulation"]
