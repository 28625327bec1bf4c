"""The 3D view's frame without its window (issue 24, item 6): the light of the view's
dynamic frame plus the 3D view drawn at 1920 x 1080 into a framebuffer on a headless
EGL context, by the window's own drawing path; what a GPU machine with no display can
measure of the issue's "view at 1920x1080 at least 120 fps" (docs/device.md).

    .venv/bin/python benchmarks/view_headless.py [--cells 24,64] [--sizes 1920x1080,1280x800]
        [--render-scale 1] [--iterations 8] [--frames 20] [--warmup 5] [--backend auto] [--quick]
        [--json benchmarks/view_headless.json --doc docs/device.md] | --from-json FILE

Each scene (``--cells``: 24 is builtin:cornell-bounce, another n the Cornell box without
lamps at n^3, ``cornell(n, lamps=False)``) runs as ``flowlight view`` runs it: a
:class:`~flowlight.apps.view.session.ViewSession` on the engine ``--backend auto``
chooses by its trial of the view's frame (:func:`flowlight.apps.view.engines.choose_engine`,
the GL engine on the headless context against OpenCL), ``--iterations`` iterations a
frame, the light orbiting (O) and the sphere moved to a new place every frame
(:func:`flowlight.apps.view.speed.moving_script`'s circle). A frame is the window's
``draw`` without the window: the light (``session.advance``, which waits for its
engine), the read-out (the volume drawn from the GL engine's textures, or read back and
uploaded; the auto exposure; the overlays' measures) and the draw (the 3D view per pixel
through :class:`~flowlight.apps.view.draw.ScaledView` at ``--render-scale``, the wall
outlines over it, into a ``--sizes`` framebuffer of RGBA8 and depth, cleared first),
then ``ctx.finish()``. Left out: imgui's controls and their draw, the swap and the
display (none on a headless machine); the window's 3D view is also a little smaller
than the window (the panel and the key strip take their part), so the 3D view here
fills every pixel, the harder case.

The sizes alternate frame by frame (the first is the issue's, the others its baseline
in the same run, on the same light), and so do two ways of timing a frame: whole (one
wait at its end: the frame time, median over ``--frames``) and in parts (a wait after
each part: the parts' medians), after ``--warmup`` frames of each. The devices (the GL
renderer, the engine's device) and the load average at the start and end are recorded.
``--quick`` (the device check's reduced mode, a test's): builtin:cornell-bounce at
320 x 200 and 160 x 100, two frames after one.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from flowlight.apps.benchdoc import (
    add_output_arguments,
    check_doc,
    from_json,
    full_command,
    load_line,
    machine_state,
    measurement_words,
    publish,
    script_main,
)
from flowlight.apps.view.draw import ResidentDisplay, ScaledView, SceneDrawer, drawn_on_device
from flowlight.apps.view.engines import choose_engine
from flowlight.apps.view.outline import Outline
from flowlight.apps.view.overlays import Overlays
from flowlight.apps.view.session import Settings, ViewSession
from flowlight.apps.view.speed import moving_script
from flowlight.io.builtins import builtin_scene, cornell
from flowlight.model.errors import FlowlightError
from flowlight.render.renderer import Renderer, create_context
from flowlight.render.surfaces import OBJECT_ALBEDO

PROGRAM = ".venv/bin/python benchmarks/view_headless.py"
TARGET_FPS = 120.0
"""Issue 24 on a GPU machine: the view at 1920 x 1080 at least 120 fps."""
TARGET_SIZE = "1920x1080"
PARTS = ("light", "read-out", "draw")
"""A frame's parts, in order (see the module)."""
QUICK = {"cells": [24], "sizes": ["320x200", "160x100"], "frames": 2, "warmup": 1}


def _size(text: str) -> str:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"a size is WIDTHxHEIGHT (1920x1080), not {text!r}") from None
    if not (1 <= w <= 8192 and 1 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"a size's sides are 1 to 8192 pixels, not {text!r}")
    return f"{w}x{h}"


def _list(kind):
    def parse(text: str) -> list:
        items = [kind(v.strip()) for v in text.split(",") if v.strip()]
        if not items:
            raise argparse.ArgumentTypeError(f"a comma-separated list, not {text!r}")
        return items
    return parse


def _cells(text: str) -> int:
    n = int(text)
    if not 8 <= n <= 256:
        raise argparse.ArgumentTypeError(f"a scene is 8 to 256 cells a side, not {text}")
    return n


def scene_of(n: int):
    """builtin:cornell-bounce at 24 cells, else the Cornell box without lamps at ``n``."""
    return builtin_scene("cornell-bounce") if n == 24 else cornell(n, lamps=False).replace(name=f"cornell-{n}")


class HeadlessView:
    """The window's drawing pieces for ``session`` on ``renderer``'s context (the drawer,
    the render scale's view, the outlines, the overlays, the resident display where the
    engine draws from its textures) and a framebuffer per size."""

    def __init__(self, session: ViewSession, renderer: Renderer, sizes, scale: float, frames: int):
        self.session, self.renderer, self.ctx, self.scale = session, renderer, renderer.ctx, scale
        self.drawer = SceneDrawer(self.ctx, session.walls, renderer, pixel_walls=session.pixel_walls)
        self.resident = ResidentDisplay(self.drawer, session.dyn) if drawn_on_device(session.backend_name, session) else None
        with renderer.current():
            self.scaled = ScaledView(self.drawer)
            self.outline = Outline(renderer, session.walls)
            self.overlays = Overlays(self.ctx)
            self.targets = {size: self.ctx.simple_framebuffer(tuple(int(v) for v in size.split("x")), components=4) for size in sizes}
        self.n = session.scene.shape[2]
        self._moves = moving_script(self.n, frames)  # [0]: the orbit's setting; then a place a frame
        self._drawn = None
        self.frames = 0

    def _wait(self) -> None:
        with self.renderer.current():
            self.ctx.finish()

    def frame(self, size: str, parts: bool) -> dict:
        """One frame drawn at ``size``: its ms, whole, and with ``parts`` each part's
        (a wait after each)."""
        session, clock = self.session, time.perf_counter
        self.frames += 1
        start = clock()
        session.place_object(self._moves[self.frames]["object"])  # the sphere's new place, as the script moves it
        session.advance()  # waits for the engine
        light = clock()
        volume = session.volume(self.resident)
        if volume is not self._drawn:
            self.drawer.show(session, volume)
            self._drawn = volume
        self.drawer.set_objects(session.objects, OBJECT_ALBEDO)
        shown = self.overlays.measure(session, volume, self.drawer)
        if parts:
            self._wait()
        read = clock()
        s, fbo = session.settings, self.targets[size]
        drawn = None if session.coefficients is not None else volume
        with self.renderer.current():
            previous = self.ctx.fbo
            try:
                fbo.use()
                fbo.clear(0.08, 0.08, 0.1, 1.0, depth=1.0)
                self.scaled.draw((0, 0, *fbo.size), self.scale, session.camera, s.mode, s.fudge, s.exposure, drawn, walls=s.walls,
                                 tone=session.tone, after=lambda viewport: self.outline.draw(viewport, session.camera, session.scene.shape),
                                 **shown)
                self.ctx.finish()
            finally:
                self.renderer.restore(previous)  # never leave bound a framebuffer that is released (none before: the scratch)
        end = clock()
        out = {"frame": (end - start) * 1e3}
        if parts:
            out.update({"light": (light - start) * 1e3, "read-out": (read - light) * 1e3, "draw": (end - read) * 1e3})
        return out

    def release(self) -> None:
        with self.renderer.current():
            for fbo in self.targets.values():
                fbo.release()
            self.outline.release()
            self.overlays.release()
            self.scaled.release()
        if self.resident is not None:
            self.resident.release()
        self.drawer.release()  # and the renderer


def measure_scene(n: int, args, ctx) -> list[dict]:
    """The rows of one scene: a row per size, its frame and parts (medians, ms)."""
    from flowlight.backends.gl import GLOptions

    scene = scene_of(n)
    settings = Settings(iterations_per_frame=args.iterations)
    # the window's engine: --backend auto's trial on its own context (apps.view.engines), GL unpacked (ViewWindow.gl_options)
    backend = "gl" if args.backend == "auto" else args.backend
    options = GLOptions(context=ctx, pack="off") if backend == "gl" else None
    engine = choose_engine(args.backend, backend, options, scene, settings, resident=True)
    session = ViewSession(scene, engine.backend, engine.options, settings)
    session.press("o")  # the light orbits from where it is
    times = {(size, parts): [] for size in args.sizes for parts in (False, True)}
    view = HeadlessView(session, Renderer(ctx), args.sizes, args.render_scale, (args.warmup + args.frames) * len(times))
    try:
        for k in range(args.warmup + args.frames):
            for (size, parts), kept in times.items():
                ms = view.frame(size, parts)
                if k >= args.warmup:
                    kept.append(ms)
        device = session.sim.backend.describe()
        path, display = session.dyn.path, "resident" if view.resident is not None else "read back"
    finally:
        view.release()
        session.release()
    rows = []
    for size in args.sizes:
        whole, parted = times[(size, False)], times[(size, True)]
        frame = statistics.median(t["frame"] for t in whole)
        rows.append({"cells": n, "scene": scene.name, "size": size, "render_scale": args.render_scale, "backend": engine.backend,
                     "engine": engine.record(), "device": device, "path": path, "display": display, "frame_ms": frame,
                     "fps": 1e3 / frame, "frames_ms": [t["frame"] for t in whole],
                     "parts_ms": {p: statistics.median(t[p] for t in parted) for p in PARTS},
                     "parted_frame_ms": statistics.median(t["frame"] for t in parted)})
        print(json.dumps({k: v for k, v in rows[-1].items() if k != "frames_ms"}), flush=True)
    return rows


def render(document: dict) -> str:
    """The table of a document: each scene and size, its frame and parts; the target."""
    machine, rows = document["machine"], document["rows"]
    gl = document["gl"]
    lines = [f"Run {document['date_utc']} UTC, {machine['platform']}, {machine['cpu_count']} CPUs; {load_line(machine)}",
             f"GL: {gl['renderer']} ({gl['vendor']}), a headless EGL context. {document['iterations']} iterations a frame, "
             f"the light orbiting and the sphere moved every frame, render scale {document['render_scale']:g}; the sizes "
             f"alternated frame by frame, median of {document['frames']} frames after {document['warmup']}. The frame is timed "
             "whole (one wait at its end); its parts in frames interleaved with those, a wait after each. No imgui, no swap.", "",
             "| scene | size | engine (device) | frame ms | fps | light ms | read-out ms | draw ms |",
             "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    for r in rows:
        p = r["parts_ms"]
        lines.append(f"| {r['scene']} ({r['cells']}^3) | {r['size'].replace('x', ' x ')} | {r['backend']}, {r['display']} "
                     f"({r['device']}) | {r['frame_ms']:.2f} | {r['fps']:.1f} | {p['light']:.2f} | {p['read-out']:.2f} | {p['draw']:.2f} |")
    lines.append("")
    at = [r for r in rows if r["size"] == TARGET_SIZE]
    if at:
        verdicts = "; ".join(f"{r['scene']} {r['fps']:.1f} fps ({'meets' if r['fps'] >= TARGET_FPS else 'misses'} it)" for r in at)
        lines.append(f"Against issue 24's target on a GPU, the view at 1920 x 1080 at least {TARGET_FPS:g} fps "
                     f"({1e3 / TARGET_FPS:.2f} ms a frame), its frame without the window: {verdicts}. "
                     "The window adds imgui and the swap to this.")
    else:
        lines.append(f"Issue 24's target (the view at 1920 x 1080, {TARGET_FPS:g} fps) needs the size {TARGET_SIZE}; "
                     f"this run drew {', '.join(dict.fromkeys(r['size'] for r in rows))}.")
    base = [r for r in rows if r["size"] != rows[0]["size"]]
    if base:
        pairs = [(next(a for a in rows if a["cells"] == b["cells"] and a["size"] == rows[0]["size"]), b) for b in base]
        lines.append("Beside the baseline: " + "; ".join(
            f"{a['scene']} {a['size'].replace('x', ' x ')} / {b['size'].replace('x', ' x ')}: frame {a['frame_ms'] / b['frame_ms']:.2f}x, "
            f"draw {a['parts_ms']['draw'] / max(b['parts_ms']['draw'], 1e-9):.2f}x" for a, b in pairs) + ".")
    return "\n".join(lines) + "\n"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="view_headless.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--cells", type=_list(_cells), default=[24, 64], help="the scenes, cells a side (24: builtin:cornell-bounce)")
    parser.add_argument("--sizes", type=_list(_size), default=[TARGET_SIZE, "1280x800"],
                        help="framebuffer sizes, the first measured, the others its baseline (default 1920x1080,1280x800)")
    parser.add_argument("--render-scale", type=float, default=1.0, help="the 3D view's render scale (the window's --render-scale)")
    parser.add_argument("--iterations", type=int, default=8)
    parser.add_argument("--frames", type=int, default=20, help="frames timed of each size and way (whole, parts)")
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--backend", choices=("auto", "gl", "opencl", "numpy"), default="auto")
    parser.add_argument("--quick", action="store_true", help="a tiny run: " + ", ".join(f"--{k} {v}" for k, v in QUICK.items()))
    add_output_arguments(parser, "benchmarks/view_headless.json")
    return parser


def run(args: argparse.Namespace) -> int:
    parser = _parser()
    if args.from_json:
        return from_json(parser, args, PROGRAM, render)
    words = measurement_words(parser, args)
    if args.quick:
        for key, value in QUICK.items():
            setattr(args, key, value)
    if args.frames < 1 or args.warmup < 0 or not 0 < args.render_scale <= 1 or not 1 <= args.iterations <= 512:
        raise FlowlightError("--frames is at least 1, --warmup at least 0, --render-scale in (0, 1], --iterations 1 to 512")
    check_doc(args)
    machine = machine_state()
    machine["load_average_at_start"] = machine.pop("load_average")
    ctx = create_context()
    try:
        gl = {"renderer": ctx.info["GL_RENDERER"], "vendor": ctx.info["GL_VENDOR"], "version": ctx.info["GL_VERSION"]}
        rows = [row for n in args.cells for row in measure_scene(n, args, ctx)]
    finally:
        ctx.release()
    machine["load_average_at_end"] = machine_state()["load_average"]
    document = dict(command=full_command(PROGRAM, words, args.json, args.doc), date_utc=time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
                    machine=machine, gl=gl, iterations=args.iterations, render_scale=args.render_scale, frames=args.frames,
                    warmup=args.warmup, target_fps=TARGET_FPS, target_size=TARGET_SIZE, rows=rows)
    body = render(document)
    publish(args, document, PROGRAM, words, body)
    print(body, end="")
    return 0


main = script_main(run, _parser, "view_headless.py")


if __name__ == "__main__":
    raise SystemExit(main())
