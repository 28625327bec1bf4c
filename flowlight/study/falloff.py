"""The fall-off section: how light falls with distance from a single light in open space,
physical light (1/r in 2D, 1/r^2 in 3D) against the flow's steady state per kernel (a
discrete Green's function: log(R/r) in 2D, about 1/r in 3D); fitted powers, the distance
where the flow's logarithm reaches zero, and the radial profiles as a chart.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flowlight.light.physical import fluence
from flowlight.model.config import KERNELS
from flowlight.model.steady import steady_state
from flowlight.study.formatting import md_table, num, write_chart_png
from flowlight.study.measures import fit_power, radial_profile
from flowlight.study.scenes import Profile, open_field

# (dims, kernels): per dimension the face kernel and the fullest, the first and the last
# of config.KERNELS (4 and 8, 6 and 26), the two ends of the trade
FALLOFF_KERNELS = tuple((dims, (kernels[0], kernels[-1])) for dims, kernels in KERNELS.items())


def _relative_profile(radii: np.ndarray, light: np.ndarray) -> dict:
    """The profile for the chart: radii, and light relative to the first ring's."""
    return dict(radii=radii.tolist(), light=(light / light[0]).tolist() if light.size else [])


def measure_falloff(profile: Profile) -> dict:
    """``{dims}d-physical``: the fitted ``power`` of physical light; ``{dims}d-k{k}``: the
    flow's fitted ``power``, ``log_zero`` (the r where a fitted a + b ln r reaches 0) and
    ``boundary_distance``. Each also holds its profile, ``radii`` and ``light`` (relative
    to the first ring at r >= 2), over the rings the fits use."""
    data = {}
    for dims, kernels in FALLOFF_KERNELS:
        n = profile.open2d if dims == 2 else profile.open3d
        scene = open_field(n, dims)
        centre = (n // 2 + 0.5,) * dims
        physical = fluence(scene, source_samples=1)
        rmax = n // 2 - 2
        pr, pv = radial_profile(physical, centre, max_radius=rmax)
        keep = pr >= 2
        pp = fit_power(pr[keep], pv[keep])[0] if keep.sum() >= 3 else None
        for k in kernels:
            flow = steady_state(scene, kernel=k)
            fr, fv = radial_profile(flow, centre, max_radius=rmax)
            sel = (fr >= 2) & (fr <= rmax)
            fp, zero = None, None
            if sel.sum() >= 3:
                fp, _ = fit_power(fr[sel], fv[sel])
                # in 2D the flow falls as log(R / r): fit v = a + b ln r; it reaches 0 at R
                slope, intercept = np.polyfit(np.log(fr[sel]), fv[sel], 1)
                zero = float(np.exp(-intercept / slope)) if slope < 0 else None
            data[f"{dims}d-k{k}"] = dict(power=fp, log_zero=zero, boundary_distance=n / 2, **_relative_profile(fr[sel], fv[sel]))
        data[f"{dims}d-physical"] = dict(power=pp, **_relative_profile(pr[keep], pv[keep]))
    return data


def markdown_falloff(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_falloff`'s figures."""
    rows = []
    for dims, kernels in FALLOFF_KERNELS:
        rows.append([f"{dims}D", "physical", num(data[f"{dims}d-physical"]["power"]), "-"])
        for k in kernels:
            case = data[f"{dims}d-k{k}"]
            rows.append([f"{dims}D", f"flow k{k}", num(case["power"]), num(case["log_zero"])])
    return "\n".join(
        [
            "## Fall-off from a single light",
            "",
            "One light at the centre of an open grid with a dark boundary. Physical light "
            "falls as 1/r (2D) and 1/r^2 (3D); the flow's steady state is a discrete "
            "Green's function of the Laplacian with the boundary at distance R, so it falls "
            "as log(R/r) in 2D and about 1/r in 3D. The fitted power over 2 <= r <= R - 2, "
            "and for the flow the R at which a fitted a + b ln r reaches 0 (near the "
            "boundary's distance in 2D, where the flow is logarithmic):",
            "",
            md_table(["dims", "field", "fitted power", "R where a + b ln r = 0"], rows),
            "",
            f"The boundary is at distance {profile.open2d // 2} (2D) and {profile.open3d // 2} (3D) from the light.",
            "",
            "![Fall-off](study/falloff.png)",
            "",
        ]
    )


def chart_falloff(data: dict, profile: Profile, out: Path) -> None:
    """``out/falloff.png``: the radial profiles on log-log axes, one panel per dimension."""
    import altair as alt  # a large import, only needed where charts are drawn

    values = []
    for dims, kernels in FALLOFF_KERNELS:
        for what, key in [("physical", f"{dims}d-physical")] + [(f"flow k{k}", f"{dims}d-k{k}") for k in kernels]:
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
