"""A torch carried through the dark room, written into the light scratchpad each frame.

The scratchpad holds light for one frame only (the talk's "separate map that is created
from scratch every frame"); what the torch leaves behind is the light that had already
flowed into the volume, and that fades as the flow catches up. Run:

    .venv/bin/python demos/scratchpad_trail.py [--out trail.gif] [--frames 60]

It writes an animated GIF (OpenImageIO) and a PNG of the last frame, and checks what it
shows: the trail behind the torch is lit but fainter than the torch's own cell, and it
keeps fading once the torch has passed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import flowlight as fl
from flowlight.io.images import preview, write_image
from flowlight.light.frame import LitSimulation


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/scratchpad-trail.gif"))
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--iterations", type=int, default=12, help="iterations per frame")
    args = parser.parse_args(argv)
    args.out.parent.mkdir(parents=True, exist_ok=True)

    room = fl.builtin_scene("room")
    dark = room.replace(emission=np.zeros(room.shape + (3,), np.float32))
    lit = LitSimulation(fl.Simulation(dark))
    path = [(31, int(x)) for x in np.linspace(6, 90, args.frames)]  # across both rooms, through the door
    frames = []
    history = []
    exposure = float(np.log2(4.0 / 80.0))  # fixed, so that the frames compare
    for y, x in path:
        lit.scratchpad.add((y, x), (80.0, 60.0, 30.0))  # the torch, this frame only
        lit.frame(args.iterations)
        light = lit.sim.light
        frames.append(preview(light, dark.transmittance, exposure=exposure, scale=4))
        history.append(light[31, 20, 0])  # a cell the torch passed early on
    pixels = np.stack(frames)
    # OpenImageIO writes the frames as subimages of one animated GIF
    import OpenImageIO as oiio

    out = oiio.ImageOutput.create(str(args.out))
    specs = [oiio.ImageSpec(pixels.shape[2], pixels.shape[1], 3, "uint8") for _ in frames]
    for spec in specs:
        spec.attribute("FramesPerSecond", oiio.TypeRational, (12, 1))
        spec.attribute("oiio:LoopCount", 0)
    assert out.open(str(args.out), specs), out.geterror()
    for i, frame in enumerate(pixels):
        if i:
            assert out.open(str(args.out), specs[i], "AppendSubimage"), out.geterror()
        assert out.write_image(frame), out.geterror()
    out.close()
    write_image(args.out.with_suffix(".png"), frames[-1])

    # what the demo claims
    last = lit.sim.light
    ty, tx = path[-1]
    assert last[ty, tx, 0] > last[31, 40, 0] > 0, "the torch's cell is the brightest, the trail behind it lit"
    peak = int(np.argmax(history))
    assert history[-1] < 0.5 * history[peak], "the trail fades once the torch has passed"
    print(f"scratchpad trail: {len(frames)} frames -> {args.out} and {args.out.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
