"""The iterations section: how many iterations the plain iteration needs to reach a true
error on square rooms of growing size (and the power law they follow), how well the stop
rules predict that error (the estimated error; the raw residual), and the convergence
curves of one room as a chart.
"""

from __future__ import annotations

import math
from pathlib import Path

from flowlight.io.builtins import room
from flowlight.model.steady import steady_state
from flowlight.study.formatting import md_table, num, write_chart_png
from flowlight.study.measures import fit_power
from flowlight.study.scenes import Profile
from flowlight.study.timing import iterations_to


def measure_iterations(profile: Profile) -> dict:
    """``per_size``: room edge -> ``found`` (target -> the iterations, residual and estimate
    where the true error first reached it) and ``residual_stop`` (target -> the true error
    when the residual first fell below it); ``fits``: target -> (exponent, prefactor) of
    iterations ~ a N^p; ``curve``: (iterations, true error, residual, estimate) at every
    check on the room of edge ``profile.curve``. Targets are keyed by ``str(target)``."""
    data, fits, curves = {}, {}, []
    for n in profile.sizes:
        scene = room(n, n, channels=1)
        exact = steady_state(scene, kernel=4)
        found, residual_stop, curve = iterations_to(
            scene, exact, profile.targets, max_iterations=8 * n * n, chunk=max(8, n // 4)
        )
        data[n] = dict(found={str(k): v for k, v in found.items()}, residual_stop={str(k): v for k, v in residual_stop.items()})
        if n == profile.curve:
            curves = curve
    for target in profile.targets:
        xs = [n for n in profile.sizes if str(target) in data[n]["found"]]
        ys = [data[n]["found"][str(target)]["iterations"] for n in xs]
        if len(xs) >= 2:
            fits[str(target)] = fit_power(xs, ys)
    return dict(per_size=data, fits=fits, curve=curves)


def markdown_iterations(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_iterations`'s figures."""
    rows = []
    for n, size in data["per_size"].items():
        found, residual_stop = size["found"], size["residual_stop"]
        row = [f"{n}^2"]
        for target in profile.targets:
            f = found.get(str(target))
            row.append("-" if f is None else f"{f['iterations']}")
        for target in profile.targets:
            f = found.get(str(target))
            row.append("-" if f is None else num(f["estimate"] / target, 2))
        for target in profile.targets:
            row.append(num(residual_stop.get(str(target)), 2))
        rows.append(row)
    fits = data["fits"]
    header = ["room"] + [f"iterations to {t:g}" for t in profile.targets]
    header += [f"estimate / true at {t:g}" for t in profile.targets]
    header += [f"true error when residual < {t:g}" for t in profile.targets]
    fit_text = ", ".join(f"{t}: iterations ~ {a:.3g} N^{p:.2f}" for t, (p, a) in fits.items())
    text = [
        "## Iterations: how many, and how well the stop rules predict the error",
        "",
        "Square rooms of N x N cells (the built-in room's layout scaled: two rooms, a door, "
        "one light of the same total power), 1 channel, kernel 4, dark boundary, float32, "
        "numpy backend. *Iterations to e*: the first iteration whose true relative max "
        f"error against `steady_state` is at most e (checked every N/4 iterations). "
        "*Estimate / true*: the stop rule's estimated error there, divided by the target "
        "(near 1: the estimate tells the truth; above 1: it would stop later, safely). "
        "*True error when residual < e*: where the raw residual rule would have stopped.",
        "",
        md_table(header, rows),
        "",
        f"Fitted: {fit_text}." if fits else "",
        "",
        "![Convergence curves](study/convergence.png)",
        "",
    ]
    return "\n".join(text)


def chart_convergence(data: dict, profile: Profile, out: Path) -> None:
    """``out/convergence.png``: true error, residual and estimated error against iterations."""
    import altair as alt  # a large import, only needed where charts are drawn

    n = profile.curve
    values = []
    for it, err, res, est in data["curve"]:
        for name, v in (("true error", err), ("residual", res), ("estimated error", est)):
            if v and math.isfinite(v) and v > 0:
                values.append({"iterations": it, "value": v, "measure": name})
    chart = (
        alt.Chart(alt.Data(values=values), title=f"Room {n}^2, kernel 4, float32: error against iterations")
        .mark_line()
        .encode(
            x=alt.X("iterations:Q"),
            y=alt.Y("value:Q", scale=alt.Scale(type="log"), title="relative max"),
            color="measure:N",
        )
        .properties(width=520, height=300)
    )
    write_chart_png(chart, out / "convergence.png")
