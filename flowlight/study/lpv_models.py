"""The second model beside the flow, where the light goes: light propagation volumes
(``Simulation(model="lpv")``, DESIGN.md) and the flow on the same scenes and measures as
the kernels, fall-off and colour-bleeding sections. Model error against the physical
fluence beside a free-standing wall and the light in its shadow; leaks through a
one-cell wall and through diagonal gaps; anisotropy (the "square light" of a point
source, against the physical ratio at the same cells); fall-off; and the one-bounce
Cornell box against the physical one-bounce reference.

Every field compared is a steady state in float64 (:func:`flowlight.steady_state`,
:func:`flowlight.model.lpv.lpv_steady_state`), the lpv read as its mean intensity
``Y0 v0`` (DESIGN.md), each up to the best global scale (:mod:`flowlight.study.measures`).
"""

from __future__ import annotations

import time

import numpy as np

from flowlight.backends.models import MODELS as REGISTERED_MODELS
from flowlight.backends.models import get_model
from flowlight.io.builtins import cornell
from flowlight.light.direct import PointLight, bounce_emission, direct_light
from flowlight.light.physical import bounce_fluence, fluence
from flowlight.light.traversal import exposed_faces
from flowlight.model.lpv import directional_from_faces
from flowlight.model.steady import steady_state
from flowlight.solve.simulation import Simulation
from flowlight.study.formatting import md_table, num
from flowlight.study.measures import RING_SAMPLES, convergence_error, fit_power, model_error, model_mask, radial_profile, ring_anisotropy, ring_radii
from flowlight.study.scenes import Profile, diagonal_gap_scene, open_field, shadow_scene, thin_wall_scene

FACE_KERNEL = {2: 4, 3: 6}
MODELS = tuple(REGISTERED_MODELS)  # ("flow", "lpv"): the registry's
BOUNCE_ROWS = MODELS + ("lpv isotropic faces",)
"""The one-bounce table's rows: each model, and the lpv with its lit faces isotropic (no
directional part D): what the clamped-cosine lobes change."""


def lpv_light(scene, directional=None) -> np.ndarray:
    """The lpv's exact steady-state light (mean intensity Y0 v0), grid + (C,), float64."""
    return get_model("lpv").steady_light(scene, directional=directional)


def steady(scene, model: str, kernel: int | None = None) -> np.ndarray:
    """The steady state of ``model`` (the flow with ``kernel``, face neighbours by default)."""
    return get_model(model).steady_light(scene, kernel=kernel or FACE_KERNEL[scene.dims])


def cornell_one_bounce(n: int, face_samples: int = 1) -> dict:
    """The Cornell box of edge ``n`` without lamps, one point light under the ceiling:
    the scene, its direct light, the lit faces and what they receive, and the physical
    one-bounce fluence with ``face_samples`` per face edge (with the seconds it took),
    and how much it moved from one point a face (``reference_change``: relative max and
    L2 over the compared cells)."""
    scene = cornell(n, lamps=False)
    lights = [PointLight(position=(n / 2, 2.5, n / 2), intensity=1000.0 * (n / 16) ** 2)]
    faces = exposed_faces(scene.transmittance)
    direct, received = direct_light(scene, lights, faces)
    start = time.perf_counter()
    physical = bounce_fluence(scene, lights, faces, face_samples=face_samples)
    seconds = time.perf_counter() - start
    coarse = bounce_fluence(scene, lights, faces) if face_samples > 1 else physical
    change = convergence_error(coarse[model_mask(scene)], physical[model_mask(scene)])
    return dict(scene=scene, lights=lights, faces=faces, direct=direct, received=received, physical=physical, physical_seconds=seconds,
                face_samples=face_samples, reference_change=dict(max=change.max, l2=change.l2))


def bounce_light(case: dict, model: str, tolerance: float = 1e-4, lobes: bool = True) -> tuple[np.ndarray, int, float]:
    """The model's one-bounce light run to an estimated ``tolerance``: (light, iterations,
    seconds). Both inject the lit faces' ``b = albedo * received`` in front of them
    (docs/bounce.md); the lpv adds its directional part, a clamped-cosine lobe about each
    face's normal (DESIGN.md, :func:`flowlight.model.lpv.directional_from_faces`), unless
    ``lobes`` is False (the ablation: the lpv with isotropic faces, as the flow's)."""
    scene, faces = case["scene"], case["faces"]
    start = time.perf_counter()
    emission = bounce_emission(scene, faces, case["received"])
    with Simulation(scene.replace(emission=emission.astype(np.float32)), model=model) as sim:
        if sim.variant.directional and lobes:
            albedo = scene.albedo.reshape(scene.cells, scene.channels).astype(np.float64)
            b = albedo[faces.solid] * case["received"]
            sim.set_directional(directional_from_faces(scene.shape, scene.channels, faces.open, faces.normals, b))
        result = sim.run_to(tolerance)
        return sim.light.astype(np.float64), result.iterations, time.perf_counter() - start


def anisotropy(scene, fields: dict, centre) -> dict:
    """``radii``, ``transient`` (the iterations N = n/2 of the transient fields), and per
    field a list of :func:`~flowlight.study.measures.ring_anisotropy` figures, one per
    radius: the steady states of ``fields`` and each model after N iterations from dark
    (``{model} after N``: the light a frame shows while it still spreads)."""
    n = scene.shape[0]
    radii = ring_radii(n)
    transient = n // 2
    fields = dict(fields)
    for model in MODELS:
        with Simulation(scene, model=model) as sim:
            sim.run(transient)
            fields[f"{model} after N"] = sim.light.astype(np.float64)
    out: dict = dict(radii=radii, transient=transient)
    for name, light in fields.items():
        out[name] = [ring_anisotropy(light, centre, r) for r in radii]
    return out


def measure_lpv_models(profile: Profile) -> dict:
    """``shadow-{d}d-{model}``: model error ``l2``, ``max`` and ``shadow_light`` (as the
    kernels section); ``aniso-{d}d``: the ring anisotropy around a point light in open
    space at several radii (:func:`anisotropy`), per model, physical, and each model
    after N iterations; ``leak-{scene}-{field}``: mean light
    ``behind`` a wall over ``front``; ``falloff-{d}d``: the fitted power per field;
    ``bounce``: the one-bounce Cornell box per model (errors, red over green, iterations,
    seconds) and the physical one."""
    data: dict = {}
    for dims in (2, 3):
        scene = shadow_scene(profile.shadow2d if dims == 2 else profile.shadow3d, dims)
        physical = fluence(scene, source_samples=4 if dims == 2 else 2)
        mask = model_mask(scene)
        shadow = mask & (physical[..., 0] <= 1e-12 * physical.max())
        for model in MODELS:
            light = steady(scene, model)
            err, scale = model_error(light, physical, mask)
            leak = float((scale * light[shadow]).mean() / physical[mask].mean()) if shadow.any() else 0.0
            data[f"shadow-{dims}d-{model}"] = dict(l2=err.l2, max=err.max, shadow_light=leak)
        # anisotropy and fall-off in open space
        n = profile.open2d if dims == 2 else profile.open3d
        scene = open_field(n, dims)
        c = n // 2
        fields = {"physical": fluence(scene, source_samples=1)}
        fields.update({model: steady(scene, model) for model in MODELS})
        centre = (c + 0.5,) * dims
        rmax = n // 2 - 2
        falloff = {}
        for name, light in fields.items():
            radii, values = radial_profile(light, centre, max_radius=rmax)
            keep = radii >= 2
            falloff[name] = fit_power(radii[keep], values[keep])[0] if keep.sum() >= 3 else None
        data[f"aniso-{dims}d"] = anisotropy(scene, fields, centre)
        data[f"falloff-{dims}d"] = falloff
    n = profile.shadow2d
    for scene in (thin_wall_scene(n), diagonal_gap_scene(n)):
        for name, light in (("flow k4", steady_state(scene, kernel=4)), ("flow k8", steady_state(scene, kernel=8)), ("lpv", lpv_light(scene))):
            v = light[..., 0]
            data[f"leak-{scene.name}-{name}"] = dict(front=float(v[:, : n // 2].mean()), behind=float(v[:, n // 2 + 2 :].mean()))
    # each lit face as s x s Lambertian points (Profile.bounce_face_samples): one point a
    # face is 39% (max) off in front of the walls on the 16^3 box, where it favoured the
    # isotropic injection
    case = cornell_one_bounce(profile.cornell, profile.bounce_face_samples)
    mask = model_mask(case["scene"])
    q = max(1, profile.cornell // 3)
    near = (slice(q, profile.cornell - q), slice(q, profile.cornell - q), slice(1, 3))

    def red_over_green(field):
        v = np.asarray(field, np.float64)[near].reshape(-1, 3).mean(axis=0)
        return float(v[0] / v[1])

    bounce = dict(n=profile.cornell, physical_seconds=case["physical_seconds"], physical_red_over_green=red_over_green(case["physical"]),
                  face_samples=case["face_samples"], reference_change=case["reference_change"])
    for model, lobes in (("flow", True), ("lpv", True), ("lpv isotropic faces", False)):
        light, iterations, seconds = bounce_light(case, model.split()[0], lobes=lobes)
        total, _ = model_error(light + case["direct"], case["direct"] + case["physical"], mask)
        indirect, _ = model_error(light, case["physical"], mask)
        bounce[model] = dict(total_l2=total.l2, total_max=total.max, indirect_l2=indirect.l2, indirect_max=indirect.max, red_over_green=red_over_green(light), iterations=iterations, seconds=seconds)
    data["bounce"] = bounce
    return data


def markdown_lpv_models(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_lpv_models`'s figures."""
    rows = []
    for dims in (2, 3):
        for model in MODELS:
            case = data[f"shadow-{dims}d-{model}"]
            label = {"flow": f"flow k{FACE_KERNEL[dims]}"}.get(model, model)  # the flow's kernel named
            rows.append([f"{dims}D", label, num(case["l2"]), num(case["max"]), num(case["shadow_light"])])
    aniso_tables, falloff_rows = [], []
    for dims in (2, 3):
        case = data[f"aniso-{dims}d"]
        names = ("physical",) + MODELS + tuple(f"{model} after N" for model in MODELS)
        ring_rows = [[name.replace("after N", f"after {case['transient']}")] + [f"{num(ring['cv'])}, {num(ring['diagonal_over_axis'])}" for ring in case[name]] for name in names]
        aniso_tables += [f"{dims}D, {'a ring' if dims == 2 else 'a shell'} of radius r (CV, diagonal / axis):", "", md_table(["field"] + [f"r = {r}" for r in case["radii"]], ring_rows), ""]
        f = data[f"falloff-{dims}d"]
        falloff_rows.append([f"{dims}D"] + [num(f[name]) for name in ("physical",) + MODELS])
    leak_rows = []
    for scene, label in (("thin-wall", "straight wall, one cell thick"), ("diagonal-gap", "zigzag wall, cells meet at corners")):
        leak_rows.append([label] + [num(data[f"leak-{scene}-{name}"]["behind"] / data[f"leak-{scene}-{name}"]["front"]) for name in ("flow k4", "flow k8", "lpv")])
    b = data["bounce"]
    bounce_rows = [
        [model, num(b[model]["total_l2"]), num(b[model]["total_max"]), num(b[model]["indirect_l2"]), num(b[model]["indirect_max"]), num(b[model]["red_over_green"]), f"{b[model]['iterations']}", num(b[model]["seconds"])]
        for model in BOUNCE_ROWS if model in b
    ]
    reference = ""
    if b.get("face_samples", 1) > 1:
        change = b["reference_change"]
        reference = (f" (each lit face {b['face_samples']} x {b['face_samples']} Lambertian points; one point a face, "
                     f"the colour-bleeding section's, differs from it by {num(change['max'])} max, {num(change['l2'])} L2)")
    bounce_rows.append(["physical one bounce", "0", "0", "0", "0", num(b["physical_red_over_green"]), "-", num(b["physical_seconds"])])
    return "\n".join(
        [
            "## Two models: the flow and light propagation volumes, where the light goes",
            "",
            "The second model (`Simulation(scene, model=\"lpv\")`, DESIGN.md \"Light propagation "
            "volumes\"): per cell the light's direction in 2 spherical-harmonic bands (2D: 3 "
            "circular-harmonic coefficients), propagated face by face with solid-angle weights. "
            "Beside it the flow with the same face neighbours (kernel 4 in 2D, 6 in 3D). Both are "
            "exact steady states, the lpv read as its mean intensity; errors up to the best "
            "global scale over open non-emitter cells, as in the kernels section.",
            "",
            f"**Beside a free-standing wall** (the kernels section's scene, {profile.shadow2d}^2 and {profile.shadow3d}^3):",
            "",
            md_table(["dims", "model", "model error L2", "model error max", "light in the shadow"], rows),
            "",
            "**Anisotropy**, the \"square light\" of a point source in open space "
            f"({profile.open2d}^2, {profile.open3d}^3, dark boundary): the light sampled (bi/trilinear) "
            f"on a ring (2D, {RING_SAMPLES[2]} angles) or shell (3D, {RING_SAMPLES[3]} directions) of radius r "
            "around it; each cell gives the coefficient of variation over the ring (std / mean: 0 is "
            "round) and the mean light along the diagonals (3D: the body diagonals) over the mean "
            "along the axes (1 is round). The steady states, then each model after N = n/2 iterations "
            "from dark, the light a frame shows while it still spreads. The physical field's own "
            "figures at r = 2 are the interpolation's error near a 1/r (1/r^2) peak.",
            "",
            *aniso_tables,
            "**Fall-off**: the power fitted to the mean light in rings (shells) at 2 <= r <= R - 2 "
            f"around that light (R = {profile.open2d // 2} in 2D, {profile.open3d // 2} in 3D). "
            "Only the physical field is a power law, so the fitted power of the others is an "
            "average over that range and moves with it: the 2D lpv's near the physical -1 is not "
            "1/r but a log(R/r) field whose local slope runs from about -0.3 near the light to "
            "below -5 near the boundary (the fall-off section's local slopes; its fit, over "
            "2 <= r < R - 2, leaves out the four cells at r = R - 2 on the axes and gives "
            "another power).",
            "",
            md_table(["dims", "physical", "flow", "lpv"], falloff_rows),
            "",
            f"**Leaks** ({profile.shadow2d}^2, the light in the left room): the mean light behind the "
            "wall over in front.",
            "",
            md_table(["wall", "flow k4", "flow k8", "lpv"], leak_rows),
            "",
            "Neither model crosses a wall of whole solid cells: light enters a cell only through "
            "its faces (the lpv, like kernel 4) and a solid cell passes nothing on. The leaks "
            "the LPV is known for come from walls thinner than a cell and from the paper's "
            "half-cell-offset geometry volume, which flowlight does not use: its occluders are whole "
            "cells (docs/lpv.md, \"Why the geometry volume is the cells' own transmittance\").",
            "",
            f"**One bounce** (the colour-bleeding section's Cornell box, {b['n']}^3, one point "
            "light): each model's bounce run to an estimated 1e-4 (the lpv's lit faces inject a "
            "clamped-cosine lobe, the flow's an isotropic emission of the same power; the row "
            "\"lpv isotropic faces\" leaves the lobes' directional part out), against "
            f"the physical one-bounce reference{reference}; red over green in the cells in front of the red "
            "wall (1: no bleeding).",
            "",
            md_table(["field", "direct + bounce L2", "direct + bounce max", "bounce L2", "bounce max", "red / green", "iterations", "seconds"], bounce_rows),
            "",
        ]
    )
