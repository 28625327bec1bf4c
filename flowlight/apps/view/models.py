"""The model the view computes (``--model flow|lpv``, P switches) and its simulation:
making it for the session's kernel, model and frame scheme, and the lpv's volume.

This module owns :func:`simulate` (a :class:`~flowlight.solve.Simulation` and its
:class:`~flowlight.light.dynamic.DynamicSimulation` for a kernel, a model and a scheme:
what the view starts with and every rebuild, K's and P's), :func:`rebuild` (the
session's simulation replaced, the light from dark, the status line saying what changed,
:mod:`flowlight.apps.explain`) and :func:`lpv_volume` (the lpv's direct plus indirect
light as coefficients, which the drawer draws, ``set_volume(coefficients=...)``, and as
its mean light, which the auto exposure, the eight lights and the overlays read). The
flow's volume is :meth:`ViewSession.volume`'s own.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from flowlight.apps import explain
from flowlight.apps.view import cascades as view_cascades
from flowlight.apps.window import model_options
from flowlight.backends.models import MODELS, get_model
from flowlight.light.dynamic import SCHEMES, DynamicSimulation
from flowlight.light.lpv_sampling import lpv_vertex_colours
from flowlight.model.errors import FlowlightError
from flowlight.solve.simulation import Simulation

VIEW_MODELS = tuple(MODELS)
"""The models the view offers: the flow and light propagation volumes."""


def simulate(scene, backend: str, options, settings, lights, objects):
    """The Simulation and DynamicSimulation of ``scene`` for ``settings``' kernel (the
    flow's; the lpv has its face neighbours), model and scheme, with ``lights`` and
    ``objects``; the simulation released where the frame refuses them. With
    ``settings.cascades`` levels, the cascades as both (:mod:`flowlight.apps.view.cascades`)."""
    if settings.cascades:
        return view_cascades.simulate(scene, backend, options, settings, lights, objects)
    lpv = get_model(settings.model).coefficients
    sim = Simulation(scene, backend=backend, options=model_options(settings.model, backend, options),
                     kernel=None if lpv else settings.kernel, model=settings.model)
    try:
        return sim, DynamicSimulation(sim, lights=lights, objects=objects, scheme=settings.scheme if lpv else "carry")
    except BaseException:
        sim.release()
        raise


def rebuild(session, **changes) -> None:
    """Replace the session's simulation with one for its settings with ``changes``
    (``kernel``, ``model``, ``scheme``) applied: the light from dark, the objects, the
    camera and the other settings kept, the status line saying what changed
    (:mod:`flowlight.apps.explain`). Refused (FlowlightError) with the old simulation left
    running where the new one cannot be made (a kernel the scene cannot converge with)."""
    settings = dataclasses.replace(session.settings, **changes)
    sim, dyn = simulate(session.scene, session.backend_name, session.options, settings, [session.light], list(session.objects))
    session.dyn.release()
    session.sim.release()
    session.sim, session.dyn = sim, dyn
    for name, value in changes.items():
        setattr(session.settings, name, value)
    session.refresh()
    light = "the light from dark"
    if "model" in changes or "scheme" in changes:
        session.status = explain.model_line(settings.model, light=light, scheme=settings.scheme)
    else:
        session.status = explain.kernel_line(settings.kernel, light=light)


def set_kernel(session, kernel: int) -> None:
    """K's and the kernel buttons' change: a new simulation with ``kernel``; with the lpv
    (face neighbours only) the kernel is kept for the flow and the status line says so."""
    if get_model(session.settings.model).coefficients:
        session.settings.kernel = kernel
        session.status = explain.kernel_refused(kernel, session.settings.model)
        return
    rebuild(session, kernel=kernel)


def next_model(session) -> None:
    """P: the next model (:data:`VIEW_MODELS`), from dark."""
    models = VIEW_MODELS
    try:
        rebuild(session, model=models[(models.index(session.settings.model) + 1) % len(models)])
    except FlowlightError as exc:
        session.status = f"model not changed: {exc}"


def lpv_volume(dyn, walls):
    """The lpv's volume this frame: ``(coefficients, light, wall colours)``, float32:
    the direct plus indirect coefficients (grid + (C, 4)), their mean light (grid +
    (C,)) and the colours at ``walls``' vertices (what the drawer shows there)."""
    coefficients = np.ascontiguousarray(dyn.total_coefficients(), np.float32)
    light = dyn.total_light(np.float32)
    return coefficients, light, lpv_vertex_colours(coefficients, walls)


__all__ = ["SCHEMES", "VIEW_MODELS", "lpv_volume", "next_model", "rebuild", "set_kernel", "simulate"]
