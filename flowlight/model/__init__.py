"""The model: what DESIGN.md defines, independent of any engine.

Owns the flow's configuration (the one table of kernels ``config.KERNELS``, the halo
``FlowConfig.halo``, the kernel's reach, boundaries, precision), the ``Scene`` and its validation (the
one array check, ``arrays.checked_array``), the resident frame's record layout and its
``#define``s (``frame.frame_defines``), the dynamic objects that write into a scene's transmittance, the sliced
atlas layout, the exact steady state and the convergence check, the volume comparison
that the cross-backend tests report with, the errors and the memory limits, and how a
notebook shows a scene, a simulation or a light volume (``display.ShowsItself``, its
drawer registered from above; ``volume.LightVolume``).

May import: numpy and scipy only; nothing else of flowlight. Every other layer builds
on this one.
"""
