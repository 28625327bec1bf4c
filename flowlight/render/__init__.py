"""Drawing a scene lit by its light volume (``flowlight render``): per pixel on the GL
renderer, or the fixed-function emulation; and the eight-light error study.

May import: :mod:`flowlight.model`, :mod:`flowlight.io`, :mod:`flowlight.backends`
(the headless GL context), :mod:`flowlight.solve`, :mod:`flowlight.light`,
:mod:`flowlight.resources`.
"""

from flowlight.render.renderer import (
    MODES,
    Camera,
    Renderer,
    Rendering,
    Surfaces,
    add_arguments,
    default_renderer,
    eight_light_errors,
    lit_volume,
    main,
    render,
    run,
    simulate,
    write_rendering,
)

__all__ = ["MODES", "Camera", "Renderer", "Rendering", "Surfaces", "add_arguments", "default_renderer", "eight_light_errors", "lit_volume", "main", "render", "run", "simulate", "write_rendering"]
