"""The view's read-out traced only at the cells its picture samples (issue 24,
flowlight.apps.view.sampled): the picture the window draws is byte for byte the one
with every cell traced, every overlay that reads other cells gets the whole volume, and
on OpenCL a wanted cell holds the same light whatever was wanted before."""

from __future__ import annotations

import numpy as np

from flowlight.apps.view import ViewSession
from flowlight.apps.view.offscreen import offscreen_view
from flowlight.apps.view.overlays import host_volume
from flowlight.apps.view.sampled import footprint
from flowlight.io.builtins import cornell
from flowlight.light.direct import PointLight
from flowlight.light.dynamic import DynamicSimulation
from flowlight.light.sampling import sample
from flowlight.model.objects import Box, Sphere

N = 32  # large enough that the walls' band leaves cells out (about 30% at 32^3)
SIZE = (160, 100)
MODES = [("pixel", "pixel"), ("pixel", "vertex"), ("fixed-function", "pixel")]


def test_no_sample_reads_a_cell_outside_its_footprint():
    """The normal rule at random points and unit normals reads nothing outside the
    footprint of [p, p + n]: every other cell NaN, the samples are the same numbers."""
    rng = np.random.default_rng(24)
    shape = (6, 7, 8)
    light = rng.random(shape + (3,)).astype(np.float32)
    for _ in range(200):
        p = rng.uniform(-0.5, np.array(shape[::-1]) + 0.5)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        first, stop = footprint(np.minimum(p, p + n)[None], np.maximum(p, p + n)[None], shape)
        only = np.full_like(light, np.nan)
        box = tuple(slice(a, b) for a, b in zip(first[0], stop[0]))
        only[box] = light[box]
        want = sample(light, p[None], n[None], 0.7, dtype=np.float32)
        assert np.array_equal(sample(only, p[None], n[None], 0.7, dtype=np.float32), want), (p, n)


def sessions(cl_context):
    from flowlight.backends.opencl import OpenCLOptions

    scene = cornell(N, lamps=True)
    made = [ViewSession(scene, "opencl", options=OpenCLOptions(context=cl_context)) for _ in range(2)]
    made[1].sampled.on = False
    for s in made:
        s.settings.iterations_per_frame = 3
    return made


# frame by frame: (light orbits, the objects): both moving, the sphere alone, a box
# added, nothing moving (the kept light, and cells sampled now that were not before)
FRAMES = [
    (True, [Sphere((12.5, 19.0, 14.0), 4.0)]),
    (True, [Sphere((13.5, 19.0, 14.0), 4.0)]),
    (False, [Sphere((19.5, 12.0, 16.0), 4.0)]),
    (False, [Sphere((19.5, 12.0, 16.0), 4.0), Box((6.0, 24.0, 8.0), (10.0, 29.0, 12.0))]),
    (False, [Sphere((19.5, 12.0, 16.0), 4.0), Box((6.0, 24.0, 8.0), (10.0, 29.0, 12.0))]),
]


def test_the_picture_is_the_same_with_only_the_sampled_cells_traced(cl_context):
    """Per pixel, vertex colours and fixed-function, frame by frame: the same bytes, the
    volume the same at the sampled cells and not everywhere (fewer cells traced); with
    the slice view on, the whole volume, and the same mean either way."""
    sampled, every = sessions(cl_context)
    try:
        for orbit, objects in FRAMES:
            for s in (sampled, every):
                s.settings.orbit, s.objects = orbit, list(objects)
                s.advance()
            wanted = sampled.sampled.wanted(sampled)
            assert every.sampled.wanted(every) is None and 0.3 < wanted.mean() < 0.9
            a, b = sampled.volume(), every.volume()
            assert np.array_equal(a[wanted], b[wanted]) and not np.array_equal(a, b)
            for mode, walls in MODES:
                for s in (sampled, every):
                    s.settings.mode, s.settings.walls = mode, walls
                pictures = [offscreen_view(s, SIZE) for s in (sampled, every)]
                assert pictures[0].max() > 0 and np.array_equal(*pictures), (mode, walls, objects)
        assert sampled.light_mean == every.light_mean  # read in full when asked
        assert np.array_equal(sampled.whole_volume(), every.whole_volume())
        # what the slice view's first frame, the errors and a probe read of the volume drawn: every cell
        assert np.array_equal(host_volume(sampled, sampled.volume()), every.volume())
        sampled.settings.slices = True  # an overlay that reads every cell: the whole volume, at once
        assert sampled.sampled.wanted(sampled) is None and np.array_equal(sampled.volume(), every.volume())
    finally:
        for s in (sampled, every):
            s.release()


def test_a_wanted_cell_holds_the_whole_reads_light(cl_context):
    """OpenCL's read-out with other wanted cells each frame (the light moved, the sphere
    moved, nothing moved), against a twin read whole each frame: the wanted cells are
    the twin's numbers, the others the flow's light alone; a whole read at the end is
    the twin's whole light (every cell left stale traced again)."""
    from flowlight import Simulation
    from flowlight.backends.opencl import OpenCLOptions

    scene = cornell(12, lamps=False)
    rng = np.random.default_rng(24)
    states = [(6.0, (5.5, 4.5, 6.0)), (7.5, (5.5, 4.5, 6.0)), (7.5, (6.5, 3.5, 7.0)), (7.5, (6.5, 3.5, 7.0)), (7.5, (6.5, 3.5, 7.0))]
    start = ([PointLight((6.0, 8.5, 6.0), intensity=300.0)], [Sphere((5.5, 4.5, 6.0), 1.5)])
    sims = [Simulation(scene, backend="opencl", options=OpenCLOptions(context=cl_context)) for _ in range(2)]
    with DynamicSimulation(sims[0], *start) as part, DynamicSimulation(sims[1], *start) as twin:
        for x, centre in states:
            for dyn in (part, twin):
                dyn.frame(2, lights=[PointLight((x, 8.5, 6.0), intensity=300.0)], objects=[Sphere(centre, 1.5)])
            wanted = rng.random(scene.shape) < 0.4
            shown, whole = part.total_light(np.float32, wanted=wanted), twin.total_light(np.float32)
            assert np.array_equal(shown[wanted], whole[wanted])
            assert np.array_equal(shown[~wanted], part.sim.light.astype(np.float32)[~wanted])
            assert whole.max() > twin.sim.light.max() > 0
        assert np.array_equal(part.total_light(np.float32), whole)
