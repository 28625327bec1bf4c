"""The motion section's Markdown and charts, from :func:`flowlight.study.motion_sweep.measure_motion`'s
figures alone (``results.json``): the lag and the model error in motion of every
scripted motion, engine and model; the Pareto front in motion (frame milliseconds
against the model error in motion); and what a 60 fps budget buys on the machine that
measured them.
"""

from __future__ import annotations

from pathlib import Path

from flowlight.model.errors import FlowlightError
from flowlight.study.formatting import md_table, num, write_chart_png
from flowlight.study.pareto import pareto_front
from flowlight.study.scenes import Profile

FRONT_MOTIONS = ("cornell", "rooms")
"""The motions whose runs span every model, kernel, iterations a frame and engine: a
front each, where their model error was measured."""
START = {"warm": "warm", "dark": "dark", "accumulate": "per frame"}
"""How a row's start reads (:data:`flowlight.study.motion_sweep.STARTS`): ``per frame``,
the lpv's frame from its own injection, the paper's operating point."""


def _kernel(row) -> str:
    return "faces" if row["kernel"] is None else str(row["kernel"])


def _config(row) -> tuple:
    return row["model"], _kernel(row), START[row["start"]], row["iterations"]


def _label(row) -> str:
    model, kernel, start, k = _config(row)
    return f"{model} {'' if row['kernel'] is None else 'k' + kernel + ' '}{start} {k}/frame {row['engine']}"


def _engines(rows) -> list:
    return list(dict.fromkeys(r["engine"] for r in rows))


def _pivot(rows) -> dict:
    """(motion, config) -> {engine: row}, in the rows' order."""
    out: dict = {}
    for r in rows:
        out.setdefault((r["motion"], r["scene"]) + _config(r), {})[r["engine"]] = r
    return out


def motion_table(rows) -> str:
    """One row per motion and configuration: the lag and the model error of the first
    engine that ran it (the engines agree, :func:`engine_spread`), each engine's ms."""
    engines = _engines(rows)
    errors = any("model_motion_max" in r for r in rows)
    header = ["motion", "model", "kernel", "start", "iterations a frame", "lag max", "lag L2", "worst max"]
    header += ["in motion max", "in motion L2", "at rest max"] if errors else []
    header += [f"ms {e}" for e in engines]
    out = []
    for (_, scene, *config), by_engine in _pivot(rows).items():
        first = next(iter(by_engine.values()))
        line = [scene, *config, num(first["max"]), num(first["l2"]), num(first["worst"])]
        if errors:
            line += [num(first.get(k)) for k in ("model_motion_max", "model_motion_l2", "model_rest_max")]
        out.append(line + [num(by_engine[e]["ms"]) if e in by_engine else "-" for e in engines])
    return md_table(header, out)


def engine_spread(rows) -> float:
    """The largest difference of the mean lag (max) between two engines on one
    configuration: how far the engines agree."""
    spread = 0.0
    for by_engine in _pivot(rows).values():
        lags = [r["max"] for r in by_engine.values()]
        spread = max(spread, max(lags) - min(lags))
    return spread


def _spreads(rows) -> str:
    """Each model's :func:`engine_spread`, and the configuration where it is largest."""
    parts = []
    for model in dict.fromkeys(r["model"] for r in rows):
        mine = [r for r in rows if r["model"] == model]
        worst = max(_pivot(mine).items(), key=lambda item: engine_spread([r for r in item[1].values()]))
        parts.append(f"the {model}'s to {num(engine_spread(mine))} (largest: {worst[0][1]}, {' '.join(map(str, worst[0][2:]))}, "
                     + ", ".join(f"{e} {num(r['max'])}" for e, r in worst[1].items()) + ")")
    return "; ".join(parts)


def front_points(rows, motion: str) -> list:
    """Every run of ``motion`` with a model error, as Pareto points: ``seconds`` a frame,
    ``error`` (the model error in motion, max), its label, engine and model."""
    return [dict(seconds=r["ms"] / 1e3, error=r["model_motion_max"], l2=r["model_motion_l2"], method=_label(r), engine=r["engine"],
                 model=r["model"], ms=r["ms"]) for r in rows if r["motion"] == motion and "model_motion_max" in r]


def budget_answer(points, budget_ms: float) -> list:
    """For each engine, the point of lowest error whose frame fits ``budget_ms``, or
    (None, the fastest point) where none fits."""
    out = []
    for engine in dict.fromkeys(p["engine"] for p in points):
        mine = [p for p in points if p["engine"] == engine]
        fits = [p for p in mine if p["ms"] <= budget_ms]
        out.append((engine, min(fits, key=lambda p: p["error"]) if fits else None, min(mine, key=lambda p: p["ms"])))
    return out


def _answer_text(answers, budget_ms: float) -> str:
    parts = []
    for engine, best, fastest in answers:
        if best is None:
            parts.append(f"{engine}: nothing fits (its fastest frame, {fastest['method']}, takes {num(fastest['ms'])} ms)")
        else:
            parts.append(f"{engine}: {best['method']} at {num(best['ms'])} ms, error in motion {num(best['error'])} (L2 {num(best['l2'])})")
    return "; ".join(parts)


def large_answer(large: dict, runs, budget_ms: float) -> str:
    """What fits the budget at the large grid: each engine's configurations with the
    most iterations a frame that fit, each with its model error in motion at the study's
    grid (where that was measured)."""
    errors = {_config(r) + (r["engine"],): r.get("model_motion_max") for r in runs if r["motion"] == "cornell"}
    parts = []
    for engine in _engines(large["rows"]):
        mine = [r for r in large["rows"] if r["engine"] == engine]
        best: dict = {}
        for r in mine:
            if r["ms"] <= budget_ms:
                best[_config(r)[:3]] = r
        if not best:
            fastest = min(mine, key=lambda r: r["ms"])
            parts.append(f"{engine}: nothing fits (its fastest frame, {_label(fastest)}, takes {num(fastest['ms'])} ms)")
            continue
        fits = [f"{_label(r)} ({num(r['ms'])} ms; error in motion at the study's grid {num(errors.get(_config(r) + (engine,)))})" for r in best.values()]
        parts.append(f"{engine}: " + ", ".join(fits))
    return "; ".join(parts)


def _fewest(rows, model, kernel, start, target) -> str:
    ks = [r["iterations"] for r in rows if _config(r)[:3] == (model, kernel, start) and r["max"] <= target]
    return str(min(ks)) if ks else "more than " + str(max((r["iterations"] for r in rows), default=0))


def _reading(data: dict) -> str:
    """The figures of the run, in words: the iterations a frame a lag target costs, the
    model error in motion against at rest, the lpv's two operating points, the front and
    the 60 fps answer."""
    cornell = [r for r in data["runs"] if r["motion"] == "cornell" and r["engine"] == data["runs"][0]["engine"]]
    if not cornell:
        return ""
    parts = []
    for model, kernel, start in (("flow", "6", "warm"), ("flow", "6", "dark"), ("lpv", "faces", "warm"), ("lpv", "faces", "per frame")):
        parts.append(f"{model} {start} {_fewest(cornell, model, kernel, start, 0.1)} and {_fewest(cornell, model, kernel, start, 0.01)}")
    text = [f"**Reading** (the Cornell box, {cornell[0]['engine']}): the fewest iterations a frame that keep the mean lag (max) under 0.1 "
            f"and under 0.01: {'; '.join(parts)}. The engines agree on the lag (the largest difference of a mean lag between two "
            f"engines on one configuration, every motion): {_spreads(data['runs'])}; what differs is the time."]
    with_error = [r for r in cornell if "model_motion_max" in r]
    pick = {(_config(r)): r for r in with_error}
    pairs = []
    for model, kernel, start in (("flow", "6", "warm"), ("flow", "26", "warm"), ("lpv", "faces", "warm"), ("lpv", "faces", "per frame")):
        for k in (1, 4, 32):
            r = pick.get((model, kernel, start, k))
            if r:
                pairs.append(f"{_label(r).rsplit(' ', 2)[0]} at {k}: {num(r['model_motion_max'])} against {num(r['model_rest_max'])}")
    if pairs:
        text.append("The model error in motion (max) against at rest: " + "; ".join(pairs) + ".")
    paper, carried = pick.get(("lpv", "faces", START["accumulate"], 8)), pick.get(("lpv", "faces", START["warm"], 8))
    if paper and carried:
        text.append(f"The lpv at its authors' operating point (8 propagation steps a frame from the frame's injection) against "
                    f"the lpv carried across frames, 8 a frame: lag {num(paper['max'])} against {num(carried['max'])}, error in "
                    f"motion {num(paper['model_motion_max'])} against {num(carried['model_motion_max'])} (at rest {num(paper['model_rest_max'])}).")
    points = front_points(data["runs"], "cornell")
    if points:
        front = pareto_front(points)
        text.append(f"On the front in motion: {len(front)} of {len(points)} runs, from {front[0]['method']} "
                    f"({num(front[0]['ms'])} ms, {num(front[0]['error'])}) to {front[-1]['method']} ({num(front[-1]['ms'])} ms, {num(front[-1]['error'])}).")
        text.append(f"**At 60 fps** ({num(data['budget_ms'])} ms a frame), the lowest error in motion whose frame fits, at {data['scene']}: "
                    f"{_answer_text(budget_answer(points, data['budget_ms']), data['budget_ms'])}.")
    large = data["large"]
    text.append(f"At {large['scene']} (the frame's time only): {large_answer(large, data['runs'], data['budget_ms'])}.")
    return " ".join(text)


def _checked(data: dict) -> dict:
    """``data`` once seen to hold this section's figures (a FlowlightError naming what it
    lacks: figures written by an older flowlight study)."""
    missing = [key for key in ("runs", "speed", "large", "budget_ms", "scene", "frames", "not_run") if key not in data]
    if missing:
        raise FlowlightError(f"results.json: motion has no {', '.join(missing)} (written by an older flowlight study?); "
                             "run flowlight study --section motion again")
    return data


def markdown_motion(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`~flowlight.study.motion_sweep.measure_motion`'s figures."""
    runs = _checked(data)["runs"]
    out = [
        "## Light in motion: the lag and the model error",
        "",
        f"Scripted motions, {data['frames']} frames each, a few iterations a frame (`flowlight.study.motion`): a point light "
        "moving at v = 1 cell a frame through the Cornell box and through the two rooms (crossing their door half-way), a sphere crossing "
        "under a still light, a light switched on and off; every engine, both models. The **lag** is each frame's light as "
        "the view shows it (direct plus indirect) against the steady state of that frame's own emission and transmittance "
        "plus the same direct light: relative max (and L2), the mean over the second half of the frames (the light in steady "
        "motion), with the worst frame's max. The **model error in motion** is each measured frame's light against the "
        "physical reference for the frame's positions (direct plus one bounce, one point a face, "
        "`flowlight.light.physical.bounce_fluence`) in the open cells not beside a wall, after the one scale that best fits "
        "the run's steady states to their references, relative to the largest reference (every frame of the second half in "
        f"2D, {profile.motion_physical} of them in 3D); \"at rest\": the frames' steady states' own error. Start: warm (the volume "
        "carried across frames), for the flow from dark each frame, for the lpv per frame: the paper's operating point, "
        "N propagation steps from the frame's own injection, summed (`DynamicSimulation(scheme=\"accumulate\")`, N + 1 "
        "iterations a frame, the first making the injection). ms: the median milliseconds a frame "
        "(the frame and the wait for the device, not the read-back) in the same run; the lag and errors are the first "
        "engine's.",
        "",
    ]
    for title, keys in (("The moving light through the Cornell box", ("cornell",)), ("Through the two rooms and their door", ("rooms",)),
                        ("A sphere crossing the light's path, a light switched on and off", ("sphere", "switch"))):
        mine = [r for r in runs if r["motion"] in keys]
        if mine:
            out += [f"**{title}**:", "", motion_table(mine), ""]
    out += ["![The lag against iterations a frame](study/motion-lag.png)", "", "![Each frame's lag at 4 iterations a frame](study/motion-frames.png)", ""]
    out += ["**Against the speed** (the Cornell box, numpy, kernel 6, warm, 4 iterations a frame):", ""]
    rows = [[num(r["v"]), num(r["max"]), num(r["l2"]), num(r["worst"]), num(r["ms"])] for r in data["speed"]]
    out += [md_table(["v (cells a frame)", "lag max", "lag L2", "worst max", "ms a frame"], rows), ""]
    for motion in FRONT_MOTIONS:
        points = front_points(runs, motion)
        if not points:
            continue
        scene = next(r["scene"] for r in runs if r["motion"] == motion)
        rows = [[p["method"], num(p["ms"]), num(p["error"]), num(p["l2"])] for p in pareto_front(points)]
        out += [f"**The Pareto front in motion**, {scene}: frame milliseconds against the model error in motion (max) of every "
                "run above (model, kernel, start, iterations a frame, engine); the runs no other beats in both:", "",
                md_table(["on the front", "ms a frame", "in motion max", "in motion L2"], rows), "",
                f"At 60 fps ({num(data['budget_ms'])} ms a frame): {_answer_text(budget_answer(points, data['budget_ms']), data['budget_ms'])}.", "",
                f"![Frame time against the model error in motion, {scene}](study/motion-pareto-{motion}.png)", ""]
    large = data["large"]
    rows = [[r["engine"], r["path"], *_config(r), num(r["ms"])] for r in large["rows"]]
    out += [f"**A frame at {large['scene']}** (the frame's time only; its steady state and reference cost too much here), "
            "from 1 iteration a frame doubling while the frame fits 60 fps:", "",
            md_table(["engine", "frame", "model", "kernel", "start", "iterations a frame", "ms a frame"], rows), ""]
    out += [_reading(data), ""]
    out += ["The engines: " + "; ".join(f"`{text}`" for text in data.get("devices", {}).values()) + ".", ""]
    if data["not_run"]:
        out += ["Not run here: " + "; ".join(f"{e} ({why})" for e, why in data["not_run"].items()) + ".", ""]
    return "\n".join(out)


def chart_motion(data: dict, profile: Profile, out: Path) -> None:
    """``out/motion-lag.png`` (the Cornell box's lag against iterations a frame),
    ``out/motion-frames.png`` (each frame's lag at 4 iterations a frame, a panel a
    motion) and ``out/motion-pareto-MOTION.png`` (the front in motion, the 60 fps budget
    marked) for each motion with model errors."""
    import altair as alt  # a large import, only needed where charts are drawn

    runs = _checked(data)["runs"]
    first = runs[0]["engine"] if runs else None
    lag = [dict(iterations=r["iterations"], lag=r["max"], run=" ".join(_config(r)[:3])) for r in runs
           if r["motion"] == "cornell" and r["engine"] == first and r["max"] > 0]
    chart = alt.Chart(alt.Data(values=lag)).mark_line(point=True).encode(
        x=alt.X("iterations:Q", scale=alt.Scale(type="log", base=2), title="iterations a frame"),
        y=alt.Y("lag:Q", scale=alt.Scale(type="log"), title="lag (rel. max, mean over the second half)"), color=alt.Color("run:N", title="model kernel start"))
    write_chart_png(chart.properties(width=520, height=320, title=f"{data['scene']}: the lag against iterations a frame ({first})"), out / "motion-lag.png")
    frames = [dict(frame=i, lag=v, run=" ".join(_config(r)[:3]), motion=r["motion"]) for r in runs if "frames_max" in r for i, v in enumerate(r["frames_max"])]
    chart = alt.Chart(alt.Data(values=frames)).mark_line().encode(
        x=alt.X("frame:Q", title="frame"), y=alt.Y("lag:Q", title="lag (rel. max)"), color=alt.Color("run:N", title="model kernel start"))
    write_chart_png(chart.properties(width=260, height=200).facet(facet=alt.Facet("motion:N", title="each frame's lag, 4 iterations a frame"), columns=2),
                    out / "motion-frames.png")
    for motion in FRONT_MOTIONS:
        points = front_points(runs, motion)
        if not points:
            continue
        scene = next(r["scene"] for r in runs if r["motion"] == motion)
        base = alt.Chart(alt.Data(values=points)).mark_point().encode(
            x=alt.X("ms:Q", scale=alt.Scale(type="log"), title="ms a frame (this machine)"),
            y=alt.Y("error:Q", scale=alt.Scale(type="log"), title="model error in motion (rel. max)"),
            color=alt.Color("engine:N"), shape=alt.Shape("model:N"), tooltip="method:N")
        line = alt.Chart(alt.Data(values=pareto_front(points))).mark_line(color="black", strokeDash=[4, 3]).encode(x="ms:Q", y="error:Q")
        rule = alt.Chart(alt.Data(values=[dict(ms=data["budget_ms"])])).mark_rule(color="grey").encode(x="ms:Q")
        write_chart_png((base + line + rule).properties(width=520, height=320, title=f"{scene}: the front in motion, 60 fps marked"),
                        out / f"motion-pareto-{motion}.png")
