"""The Python API names every misuse it can (issue 14, item 9): each raises
FlowlightError with a one-line message saying what was wrong, never a TypeError,
ValueError, AttributeError, KeyError, MemoryError or OSError from deep inside."""

from __future__ import annotations

import numpy as np
import pytest

import flowlight as fl
from flowlight import FlowlightError, Scene, Simulation

T = np.ones((4, 4), np.float32)
T[0] = 0
E = np.zeros((4, 4, 1), np.float32)
E[2, 2] = 1


def scene():
    return Scene(transmittance=T, emission=E)


MISUSES = {
    "ragged-transmittance": (lambda tmp: Scene(transmittance=[[1, 1], [1]], emission=np.zeros((2, 2, 1))), "transmittance"),
    "ragged-emission": (lambda tmp: Scene(transmittance=np.ones((2, 2)), emission=[[[1]], [[1], [2]]]), "emission"),
    "ragged-emitter-cells": (lambda tmp: Scene(transmittance=T, emitter_cells=[[1, 1], [2]], emitter_colours=[[1.0], [1.0]]), "emitter_cells"),
    "ragged-emitter-colours": (lambda tmp: Scene(transmittance=T, emitter_cells=[[1, 1]], emitter_colours=[[1.0, 2.0], [1.0]]), "emitter_colours"),
    "name-not-text": (lambda tmp: Scene(transmittance=T, emission=E, name=5), "name"),
    "empty-huge": (lambda tmp: Scene.empty((50000, 50000)), "cells"),
    "empty-negative": (lambda tmp: Scene.empty((-1, 4)), "shape"),
    "empty-text": (lambda tmp: Scene.empty("ab"), "shape"),
    "replace-unknown": (lambda tmp: scene().replace(colour=1), "colour"),
    "step-nan": (lambda tmp: Simulation(scene()).step(float("nan")), "iterations"),
    "step-inf": (lambda tmp: Simulation(scene()).step(float("inf")), "iterations"),
    "step-text": (lambda tmp: Simulation(scene()).step("x"), "iterations"),
    "step-fraction": (lambda tmp: Simulation(scene()).step(2.5), "iterations"),
    "run-nan": (lambda tmp: Simulation(scene()).run(float("nan")), "iterations"),
    "run_to-text": (lambda tmp: Simulation(scene()).run_to("x"), "tolerance"),
    "run_to-max-nan": (lambda tmp: Simulation(scene()).run_to(1e-3, float("nan")), "max_iterations"),
    "backend-none": (lambda tmp: Simulation(scene(), backend=None), "backend"),
    "backend-number": (lambda tmp: Simulation(scene(), backend=3), "backend"),
    "sky-beyond-float32": (lambda tmp: Simulation(scene(), boundary=(1e39,)), "boundary"),
    "edit-unknown": (lambda tmp: Simulation(scene()).edit(colour=1), "colour"),
    "set_light-text": (lambda tmp: Simulation(scene()).set_light("x"), "light"),
    "set_scene-none": (lambda tmp: Simulation(scene()).set_scene(None), "scene"),
    "save_scene-read-only": (lambda tmp: fl.save_scene("/proc/x.npz", scene()), "/proc/x.npz"),
    "save_scene-not-a-scene": (lambda tmp: fl.save_scene(tmp / "x.npz", "abc"), "scene"),
    "save_light-1d": (lambda tmp: fl.save_light(tmp / "l.exr", np.zeros(5)), "light"),
    "save_light-1d-npy": (lambda tmp: fl.save_light(tmp / "l.npy", np.zeros(5)), "light"),
    "save_light-objects": (lambda tmp: fl.save_light(tmp / "l.npy", np.array([object()])), "light"),
    "save_light-ragged": (lambda tmp: fl.save_light(tmp / "l.npy", [[1], [1, 2]]), "light"),
    "save_light-5-channels": (lambda tmp: fl.save_light(tmp / "l.exr", np.zeros((2, 2, 5))), "light"),
    "save_light-text": (lambda tmp: fl.save_light(tmp / "l.exr", "abc"), "light"),
    "load_scene-empty": (lambda tmp: fl.load_scene(""), "empty"),
    "load_scene-none": (lambda tmp: fl.load_scene(None), "scene"),
    "load_scene-bad-intensity": (lambda tmp: fl.load_scene("builtin:room", intensity="x"), "intensity"),
    "load_light-folder": (lambda tmp: fl.load_light(tmp), "regular file"),
    "steady_state-not-a-scene": (lambda tmp: fl.steady_state("x"), "scene"),
    "steady_state-unknown-setting": (lambda tmp: fl.steady_state(scene(), colour=1), "colour"),
    "check_convergent-no-config": (lambda tmp: fl.check_convergent(scene(), None), "config"),
    "neighbourhood-bad-dims": (lambda tmp: fl.neighbourhood(5, 4), "dims"),
}


@pytest.mark.parametrize("name", list(MISUSES))
def test_every_misuse_is_a_flowlight_error(tmp_path, name):
    call, word = MISUSES[name]
    with pytest.raises(FlowlightError) as info:
        call(tmp_path)
    message = str(info.value)
    assert message and "\n" not in message and word in message, message


def test_scene_empty_refuses_before_allocating():
    import tracemalloc

    tracemalloc.start()
    try:
        with pytest.raises(FlowlightError):
            Scene.empty((50000, 50000))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 2**20
