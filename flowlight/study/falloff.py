"""The fall-off section: how light falls with distance from a single light in open space,
physical light (1/r in 2D, 1/r^2 in 3D) against the flow's steady state per kernel (a
discrete Green's function: log(R/r) in 2D, about 1/r in 3D) and the lpv's; the local
slopes d log L / d log r at several radii (no field but the physical one is a power law,
so one fitted power depends on its range), the fitted power beside them with its range,
the distance where a fitted logarithm reaches zero, and the radial profiles as a chart.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flowlight.backends.models import get_model
from flowlight.light.physical import fluence
from flowlight.model.config import KERNELS
from flowlight.model.steady import steady_state
from flowlight.study.formatting import md_table, num, write_chart_png
from flowlight.study.measures import fit_power, radial_profile
from flowlight.study.scenes import Profile, open_field

# (dims, kernels): per dimension the face kernel and the fullest, the first and the last
# of config.KERNELS (4 and 8, 6 and 26), the two ends of the trade
FALLOFF_KERNELS = tuple((dims, (kernels[0], kernels[-1])) for dims, kernels in KERNELS.items())
SLOPE_RADII = (2, 4, 8, 16, 32)
"""Where the local slopes are taken, those the grid allows (r + 1 inside the fitted rings),
and one more, 4 cells short of the boundary (R - 4), where it pulls hardest."""


def slope_radii(boundary: int, rmax: int) -> list[int]:
    """:data:`SLOPE_RADII` that fit under ``rmax`` (the last ring used) and ``boundary - 4``."""
    radii = [r for r in SLOPE_RADII if r + 1 <= rmax]
    edge = boundary - 4
    return radii + [edge] if edge >= 2 and edge + 1 <= rmax and edge not in radii else radii


def ring_mean_radii(shape, centre, max_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(radii, mean distance) of the unit rings (shells) of
    :func:`~flowlight.study.measures.radial_profile`: where each ring's cells lie on
    average, a better abscissa than its centre k + 0.5 for a field falling fast near r."""
    coords = np.indices(tuple(shape)).astype(np.float64) + 0.5
    distance = np.sqrt(sum((c - float(x)) ** 2 for c, x in zip(coords, centre)))
    return radial_profile(distance[..., None], centre, max_radius=max_radius)


def local_slopes(radii: np.ndarray, values: np.ndarray, at, mean_radii: np.ndarray | None = None) -> list[float | None]:
    """d log L / d log r at each radius of ``at`` (integers) from a radial profile of
    unit rings centred at k + 0.5 (:func:`~flowlight.study.measures.radial_profile`): the
    difference of log L over that of log r between the rings either side of r (centres
    r - 0.5 and r + 0.5), r each ring's ``mean_radii`` (its centre if not given); None
    where either ring is missing or its light is not positive."""
    where = {float(r): i for i, r in enumerate(radii)}
    mean = np.asarray(radii if mean_radii is None else mean_radii, np.float64)
    out = []
    for r in at:
        lo, hi = where.get(r - 0.5), where.get(r + 0.5)
        ok = lo is not None and hi is not None and values[lo] > 0 and values[hi] > 0
        out.append(float(np.log(values[hi] / values[lo]) / np.log(mean[hi] / mean[lo])) if ok else None)
    return out


def field_slopes(scene, light: np.ndarray, at) -> list[float | None]:
    """:func:`local_slopes` at ``at`` of ``light`` about the centre of an
    :func:`~flowlight.study.scenes.open_field` ``scene``, each ring at its mean radius,
    over the rings the section uses (r <= R - 2)."""
    n = scene.shape[0]
    centre, rmax = (n // 2 + 0.5,) * scene.dims, n // 2 - 2
    radii, values = radial_profile(light, centre, max_radius=rmax)
    mean_of = dict(zip(*ring_mean_radii(scene.shape, centre, rmax)))
    return local_slopes(radii, values, at, np.array([mean_of[r] for r in radii]))


def _relative_profile(radii: np.ndarray, light: np.ndarray) -> dict:
    """The profile for the chart: radii, and light relative to the first ring's."""
    return dict(radii=radii.tolist(), light=(light / light[0]).tolist() if light.size else [])


def measure_falloff(profile: Profile) -> dict:
    """``{dims}d-physical``: the fitted ``power`` of physical light; ``{dims}d-k{k}`` (the
    flow) and ``{dims}d-lpv``: the fitted ``power``, ``log_zero`` (the r where a fitted
    a + b ln r reaches 0) and ``boundary_distance``. Each also holds ``slope_radii`` and
    ``slopes`` (:func:`local_slopes`), ``fit_range`` ([2, R - 2]: the fits use the rings
    2 <= r < R - 2) and its profile, ``radii``
    and ``light`` (relative to the first ring at r >= 2), over the rings the fits use."""
    data = {}
    for dims, kernels in FALLOFF_KERNELS:
        n = profile.open2d if dims == 2 else profile.open3d
        scene = open_field(n, dims)
        centre = (n // 2 + 0.5,) * dims
        physical = fluence(scene, source_samples=1)
        rmax = n // 2 - 2
        at = slope_radii(n // 2, rmax)
        pr, pv = radial_profile(physical, centre, max_radius=rmax)
        keep = (pr >= 2) & (pr <= rmax)  # the rings 2 <= r < rmax, as the models' fits
        pp = fit_power(pr[keep], pv[keep])[0] if keep.sum() >= 3 else None
        fields = [(f"k{k}", steady_state(scene, kernel=k)) for k in kernels] + [("lpv", get_model("lpv").steady_light(scene))]
        for name, light in fields:
            fr, fv = radial_profile(light, centre, max_radius=rmax)
            sel = (fr >= 2) & (fr <= rmax)
            fp, zero = None, None
            if sel.sum() >= 3:
                fp, _ = fit_power(fr[sel], fv[sel])
                # in 2D the flow falls as log(R / r): fit v = a + b ln r; it reaches 0 at R
                slope, intercept = np.polyfit(np.log(fr[sel]), fv[sel], 1)
                zero = float(np.exp(-intercept / slope)) if slope < 0 else None
            data[f"{dims}d-{name}"] = dict(power=fp, log_zero=zero, boundary_distance=n / 2, fit_range=[2, rmax], slope_radii=at,
                                           slopes=field_slopes(scene, light, at), **_relative_profile(fr[sel], fv[sel]))
        data[f"{dims}d-physical"] = dict(power=pp, fit_range=[2, rmax], slope_radii=at, slopes=field_slopes(scene, physical, at),
                                         **_relative_profile(pr[keep], pv[keep]))
    return data


def _fields(dims: int, kernels) -> list[tuple[str, str]]:
    """(label, key) of each field of a dimension: physical, the flow per kernel, the lpv."""
    return [("physical", f"{dims}d-physical")] + [(f"flow k{k}", f"{dims}d-k{k}") for k in kernels] + [("lpv", f"{dims}d-lpv")]


def markdown_falloff(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_falloff`'s figures."""
    tables = []
    for dims, kernels in FALLOFF_KERNELS:
        fields = _fields(dims, kernels)
        at = data[fields[0][1]]["slope_radii"]
        low, high = data[fields[0][1]]["fit_range"]
        rows = [[label] + [num(s) for s in data[key]["slopes"]] + [num(data[key]["power"]), num(data[key].get("log_zero"))] for label, key in fields]
        header = ["field"] + [f"r = {r}" for r in at] + [f"fitted power, {low} <= r < {high}", "R where a + b ln r = 0"]
        tables += [f"{dims}D, the boundary at R = {(profile.open2d if dims == 2 else profile.open3d) // 2}:", "", md_table(header, rows), ""]
    return "\n".join(
        [
            "## Fall-off from a single light",
            "",
            "One light at the centre of an open grid with a dark boundary. Physical light "
            "falls as 1/r (2D) and 1/r^2 (3D); the flow's steady state is a discrete "
            "Green's function of the Laplacian with the boundary at distance R, so it falls "
            "as log(R/r) in 2D and about 1/r in 3D, and so does the lpv's (its steady state "
            "behaves like diffusion). Only the physical field is a power law: the local "
            "slope d log L / d log r (between the unit rings either side of r) is the fall-off "
            "at each distance, and a log(R/r) field's runs from near 0 close to the light to "
            "-infinity at the boundary. The one power fitted over a range is an average of "
            "those slopes and depends on the range: a 2D field near -1 over 2 <= r < R - 2 "
            "says nothing of 1/r (the two-models section's fit, which also takes the four "
            "cells at r = R - 2 on the axes, gives the 2D lpv another power). Beside the slopes, for the flow and the lpv, the R at which "
            "a fitted a + b ln r reaches 0 (near the boundary's distance in 2D, where the "
            "field is logarithmic). The last radius is R - 4, near the boundary.",
            "",
            *tables,
            "![Fall-off](study/falloff.png)",
            "",
        ]
    )


def chart_falloff(data: dict, profile: Profile, out: Path) -> None:
    """``out/falloff.png``: the radial profiles on log-log axes, one panel per dimension."""
    import altair as alt  # a large import, only needed where charts are drawn

    values = []
    for dims, kernels in FALLOFF_KERNELS:
        for what, key in _fields(dims, kernels):
            case = data[key]
            for r, v in zip(case["radii"], case["light"]):
                values.append({"r": r, "light": v, "what": what, "dims": f"{dims}D"})
    chart = (
        alt.Chart(alt.Data(values=values))
        .mark_line(point=True)
        .encode(
            x=alt.X("r:Q", scale=alt.Scale(type="log"), title="distance from the light (cells)"),
            y=alt.Y("light:Q", scale=alt.Scale(type="log"), title="light / light at r = 2"),
            color="what:N",
        )
        .properties(width=300, height=260)
        .facet(column="dims:N")
        .properties(title="Radial fall-off from a single light in open space")
    )
    write_chart_png(chart, out / "falloff.png")
