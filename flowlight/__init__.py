"""flowlight: cheap and dirty irradiance volumes, light that flows through a grid.

A teaching simulator of Rune Vendler's iterative light flow, with one model contract
(DESIGN.md) and several engines that compute it: the numpy reference, OpenCL kernels
and moderngl fragment shaders.
"""

from .config import FlowConfig, neighbourhood
from .errors import FlowlightError, NotConvergentError
from .scene import Scene
from .backends import get_backend, backend_names

__version__ = "0.1.0"

__all__ = [
    "FlowConfig",
    "FlowlightError",
    "NotConvergentError",
    "Scene",
    "get_backend",
    "backend_names",
    "neighbourhood",
]

from .simulation import RunResult, Simulation  # noqa: E402
from .steady import check_convergent, steady_state  # noqa: E402
from .sceneio import load_scene, save_scene, save_light, load_light  # noqa: E402
from .builtins import builtin_scene  # noqa: E402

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
]

from .sampling import sample  # noqa: E402

__all__ += ["sample"]
