"""Scenes and light fields in and out of files.

Scene sources, for :func:`load_scene`:

- ``builtin:NAME``: a built-in scene (``flowlight scenes`` lists them);
- a scene file ``*.npz`` (see ``docs/scene-format.md``): every field of a 2D or 3D scene,
  exactly, read with ``allow_pickle=False`` so that loading cannot run code;
- a painted image (any format OpenImageIO reads), by DESIGN.md's legend:
  black is solid; grey (channels within :data:`GREY_TOLERANCE`) is open space with
  that transmittance, as stored; a coloured pixel is an emitter in open space, its
  colour decoded from sRGB times ``intensity``; a fully transparent pixel is open;
- a 3D stack of painted slices: a folder of images (slice z = the z-th file in name
  order) or a multi-page TIFF (slice z = page z).

Light fields, for :func:`save_light`: ``.npy`` (the exact array) or ``.exr`` (float,
HDR; a 3D volume laid out as DESIGN.md's atlas with its shape in the metadata).
"""

from __future__ import annotations

import os
import stat
import zipfile
from pathlib import Path

import numpy as np

from flowlight.model.atlas import atlas_columns, from_atlas, to_atlas
from flowlight.io.builtins import builtin_scene
from flowlight.model.errors import FlowlightError
from flowlight.io.files import atomic_path
from flowlight.model.limits import available_memory, check_fits
from flowlight.io.images import (
    MAX_PAGES,
    check_not_picture,
    check_regular_file,
    image_attribute,
    page_specs,
    read_image,
    read_pages,
    srgb_decode,
    write_image,
)
from flowlight.model.scene import Scene

FORMAT_NAME = "flowlight-scene"
FORMAT_VERSION = 1
GREY_TOLERANCE = 2.0 / 255.0
"""A pixel whose channels differ by at most this (as stored, in [0, 1]) is grey."""
DEFAULT_INTENSITY = 100.0
"""The one default scale of painted lights, for every command and the API (``flowlight
run``, ``flowlight paint``, :func:`load_scene`): a lamp painted in full white emits 100,
as the built-in scenes' lights do."""
INTENSITY_ATTRIBUTE = "flowlight:intensity"
"""The image attribute in which a painting saved by the paint demo keeps its intensity."""
_SCENE_KEYS = {"format", "version", "name", "transmittance", "emission", "axis_transmittance", "emitter_cells", "emitter_colours", "albedo"}


# --------------------------------------------------------------------------- painted
def scene_from_pixels(pixels: np.ndarray, intensity: float = DEFAULT_INTENSITY, channels: int | None = None, where: str = "image") -> tuple[np.ndarray, np.ndarray]:
    """(transmittance, emission) of a painted ``(h, w, c)`` float image, by the legend."""
    h, w, c = pixels.shape
    if c == 1:
        colour, alpha = np.repeat(pixels, 3, axis=-1), None
    elif c == 2:
        colour, alpha = np.repeat(pixels[..., :1], 3, axis=-1), pixels[..., 1]
    else:
        colour = pixels[..., :3]
        alpha = pixels[..., 3] if c >= 4 else None
    bad = ~np.isfinite(pixels)
    if bad.any():
        y, x, _ = np.unravel_index(int(np.argmax(bad)), bad.shape)
        raise FlowlightError(f"{where}: pixel (x={x}, y={y}) is not a finite number")
    spread = colour.max(axis=-1) - colour.min(axis=-1)
    grey = spread <= GREY_TOLERANCE
    if alpha is not None:
        transparent = alpha <= 0.0
    else:
        transparent = np.zeros((h, w), bool)
    t = np.where(grey, colour.mean(axis=-1), 1.0)
    t[transparent] = 1.0
    bad = ((t < 0) | (t > 1)) & ~transparent
    if bad.any():
        y, x = np.unravel_index(int(np.argmax(bad)), bad.shape)
        raise FlowlightError(f"{where}: grey pixel (x={x}, y={y}) has value {float(t[y, x]):g}, outside [0, 1]")
    emitter = ~grey & ~transparent
    bright = emitter & (colour.max(axis=-1) > 1.0)
    if bright.any():
        y, x = np.unravel_index(int(np.argmax(bright)), bright.shape)
        rgb = ", ".join(f"{float(v):g}" for v in colour[y, x])
        raise FlowlightError(
            f"{where}: pixel (x={x}, y={y}) has colour ({rgb}), above 1: a painting's colours are read in [0, 1] "
            "(decoded from sRGB) and scaled by --intensity; divide the image by its brightest value and give that as "
            "--intensity, or write the emission into a scene file (.npz)"
        )
    if channels is None:
        channels = 3 if emitter.any() else 1
    e = np.zeros((h, w, channels), np.float32)
    if emitter.any():
        if channels == 1:
            raise FlowlightError(f"{where}: has coloured lights, which need 3 channels")
        e[emitter] = srgb_decode(colour[emitter]).astype(np.float32) * np.float32(intensity)
    return t.astype(np.float32), e


def check_intensity(intensity) -> float:
    """The one check of a painted lights' intensity, for every command and the API
    (``flowlight run --intensity``, ``flowlight paint --intensity``, :func:`load_scene`):
    a finite number >= 0 within float32's range (emission is float32). Returns it as a
    float; raises :class:`FlowlightError` starting ``intensity: `` otherwise."""
    try:
        value = float(intensity)
    except (TypeError, ValueError, OverflowError):
        raise FlowlightError(f"intensity: {intensity!r} is not a number") from None
    if not (np.isfinite(value) and value >= 0):
        raise FlowlightError(f"intensity: {intensity!r} is not a finite number >= 0")
    if value > float(np.finfo(np.float32).max):
        raise FlowlightError(f"intensity: {value:g} is beyond float32's range (painted lights are held in float32)")
    return value



def painted_intensity(path) -> float | None:
    """The intensity a painted image keeps in its :data:`INTENSITY_ATTRIBUTE` (the paint
    demo saves it), or None where it keeps none, or none that passes
    :func:`check_intensity`."""
    try:
        return check_intensity(image_attribute(Path(path), INTENSITY_ATTRIBUTE))
    except FlowlightError:  # no attribute, not an image, or a value out of range
        return None

# What loading a painting holds per pixel, beyond the decoded pixels (4 bytes a channel):
# the legend's masks and planes and the scene's own float32 fields (measured about 70).
LOAD_BYTES_PER_CELL = 96


def _check_load_fits(where, shape, channels: int) -> None:
    cells = int(np.prod(shape, dtype=np.float64))
    check_fits(cells * (4 * channels + LOAD_BYTES_PER_CELL), f"{where}: loading a {'x'.join(map(str, shape))} painting")


# Compressions that change pixel values (OpenImageIO's names): a painting stored with
# one of them no longer has the legend's exact colours.
_LOSSY_COMPRESSIONS = {"jpeg": "JPEG", "ojpeg": "JPEG", "dwaa": "DWAA", "dwab": "DWAB", "b44": "B44", "b44a": "B44A", "pxr24": "PXR24"}


def lossy_format(path) -> str:
    """What makes an image file lossy (``"a JPEG"``, ``"a lossy WebP"``, ``"a TIFF with
    JPEG compression"``), or ``""`` where it keeps its values exactly. Read from the
    file's first bytes (whatever its name) and, for TIFF and OpenEXR, its header."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError as exc:
        raise FlowlightError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if head[:3] == b"\xff\xd8\xff":
        return "a JPEG"
    if head[:4] == b"RIFF" and head[8:12] == b"WEBP":
        # chunks: "VP8 " is lossy, "VP8L" lossless; "VP8X" (extended) holds one of them later
        at = 12
        while at + 8 <= len(head):
            kind, size = head[at : at + 4], int.from_bytes(head[at + 4 : at + 8], "little")
            if kind == b"VP8 ":
                return "a lossy WebP"
            if kind == b"VP8L":
                return ""
            at += 8 + size + (size & 1)
        return ""
    if head[:4] in (b"II*\x00", b"MM\x00*", b"\x76\x2f\x31\x01"):
        compression = str(image_attribute(path, "compression") or "").lower()
        if compression in _LOSSY_COMPRESSIONS:
            kind = "an OpenEXR file" if head[:4] == b"\x76\x2f\x31\x01" else "a TIFF"
            return f"{kind} with {_LOSSY_COMPRESSIONS[compression]} compression"
    return ""


def check_painting(path) -> None:
    """Refuse an image that is no painting: a flowlight picture (:func:`check_not_picture`),
    or one stored lossily (a JPEG): its compression moves colours, so by DESIGN.md's
    legend it would load as a different scene (in a measured case 13 emitters instead of
    2, walls with holes, lamps turned into open cells)."""
    check_not_picture(path)
    what = lossy_format(path)
    if what:
        raise FlowlightError(
            f"{path}: {what} is lossy: its compression changes pixel colours, and a painting needs exact colours "
            "(DESIGN.md's legend: black is a wall, grey a transmittance, any other colour a lamp), so it would load "
            "as a different scene; save the painting as PNG (or lossless TIFF or EXR) from your paint program "
            "(converting this file keeps its changed colours)"
        )


def _sparse_if_few(scene: Scene) -> Scene:
    return scene.as_sparse() if scene.emitter_count * 8 < scene.cells else scene


def load_painting(path, intensity: float = DEFAULT_INTENSITY, channels: int | None = None) -> Scene:
    """A 2D scene from an image, or a 3D one from a multi-page image (one page a slice)."""
    path = check_regular_file(path)
    intensity = check_intensity(intensity)
    specs = page_specs(path)
    check_painting(path)
    if len(specs) > 1:
        return load_slices(path, intensity, channels, name=path.stem)
    w, h, c = specs[0]
    _check_load_fits(path, (h, w), c)
    t, e = scene_from_pixels(read_image(path), intensity, channels, where=str(path))
    return _sparse_if_few(Scene(transmittance=t, emission=e, name=path.stem))


def slice_files(folder) -> list[Path]:
    """The slice images of a folder, in name order: every entry not hidden (a name that
    starts with a dot). An entry that is not a regular file (a dangling link, a FIFO, a
    subfolder) is refused by name, never skipped; more than :data:`MAX_PAGES` too."""
    folder = Path(folder)
    try:
        names = sorted(name for name in os.listdir(folder) if not name.startswith("."))
    except OSError as exc:
        raise FlowlightError(f"{folder}: cannot list the folder ({exc.strerror or exc})") from None
    if not names:
        raise FlowlightError(f"{folder}: folder has no slice images")
    if len(names) > MAX_PAGES:
        raise FlowlightError(f"{folder}: has {len(names)} entries, more than the {MAX_PAGES} slices flowlight reads")
    return [check_regular_file(folder / name) for name in names]


def _slice_specs(sources) -> list[tuple[str, int, int, int]]:
    """(label, width, height, channels) of every slice, from the headers alone."""
    out = []
    for path in sources:
        specs = page_specs(path)
        check_painting(path)
        if len(specs) > 1:
            raise FlowlightError(f"{path}: a slice in a folder has {len(specs)} pages, not 1")
        out.append((str(path), *specs[0]))
    return out


def load_slices(sources, intensity: float = DEFAULT_INTENSITY, channels: int | None = None, name: str = "") -> Scene:
    """A 3D scene from painted slices: a folder of images (slice z = the z-th file in
    name order), or one multi-page image (slice z = page z). Every slice's header is
    read, and the whole volume's size checked, before any slice is decoded."""
    intensity = check_intensity(intensity)
    source = Path(sources)
    if source.is_dir():
        files = slice_files(source)
        specs = _slice_specs(files)
        name = name or source.name
    else:
        files = None
        specs = [(f"{source}" + (f" page {z}" if z else ""), *spec) for z, spec in enumerate(page_specs(source))]
        name = name or source.stem
    where0, w0, h0, _ = specs[0]
    for where, w, h, _ in specs:
        if (w, h) != (w0, h0):
            raise FlowlightError(f"{where}: slice is {w}x{h}, the first is {w0}x{h0}")
    _check_load_fits(source, (len(specs), h0, w0), max(c for *_, c in specs))
    pixels = [read_image(p) for p in files] if files is not None else read_pages(source)
    slices = [(where, p) for (where, *_), p in zip(specs, pixels)]
    has_colour = channels
    if has_colour is None:
        probe = [scene_from_pixels(p, intensity, None, where)[1].shape[-1] for where, p in slices]
        has_colour = max(probe)
    ts, es = zip(*(scene_from_pixels(p, intensity, has_colour, where) for where, p in slices))
    del slices, pixels
    return _sparse_if_few(Scene(transmittance=np.stack(ts), emission=np.stack(es), name=name))


def scene_header(source, channels: int | None = None) -> tuple[tuple[int, ...], int]:
    """(grid shape, channels at most) of a scene source from its headers alone, without
    decoding: what :func:`load_scene` would make, for a size check before loading."""
    text = _source_text(source)
    if text.startswith("builtin:"):
        scene = builtin_scene(text[len("builtin:") :])
        return scene.shape, max(scene.channels, channels or 1)
    path = _source_path(text)
    if path.is_dir():
        specs = _slice_specs(slice_files(path))
        shape = (len(specs), specs[0][2], specs[0][1])
        colour = max(c for *_, c in specs) >= 3
    elif path.suffix.lower() == ".npz":
        members = _check_npz_members(path)
        if "transmittance" not in members:
            raise FlowlightError(f"{path}: not a flowlight scene file (no 'transmittance' entry)")
        shape = members["transmittance"][0]
        colour = any(k in members and members[k][0][-1:] == (3,) for k in ("emission", "emitter_colours"))
    else:
        specs = page_specs(path)
        check_painting(path)
        w, h, c = specs[0]
        shape = (h, w) if len(specs) == 1 else (len(specs), h, w)
        colour = c >= 3
    return tuple(int(n) for n in shape), max(3 if colour else 1, channels or 1)


# --------------------------------------------------------------------------- scene files
def save_scene(path, scene: Scene) -> None:
    """Write a scene file (``.npz``), atomically, read back and compared before it
    replaces ``path``. Every field round-trips exactly."""
    path = Path(path)
    if not isinstance(scene, Scene):
        raise FlowlightError(f"scene: expected a flowlight.Scene, got {type(scene).__name__}")
    if path.suffix != ".npz":
        raise FlowlightError(f"{path}: scene files end in .npz")
    fields = {
        "format": np.array(FORMAT_NAME),
        "version": np.array(FORMAT_VERSION, np.int64),
        "name": np.array(scene.name),
        "transmittance": scene.transmittance,
    }
    if scene.is_sparse:
        fields["emitter_cells"] = scene.emitter_cells
        fields["emitter_colours"] = scene.emitter_colours
    else:
        fields["emission"] = scene.emission
    if scene.axis_transmittance is not None:
        fields["axis_transmittance"] = scene.axis_transmittance
    if scene.albedo is not None:
        fields["albedo"] = scene.albedo
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **fields)
        _verify_arrays(tmp, path, fields)


def _verify_arrays(tmp: Path, path: Path, fields: dict) -> None:
    """Read a written ``.npy`` (one array, ``fields[None]``) or ``.npz`` back and compare
    every array with what was meant: a short or damaged file never replaces the old."""
    try:
        loaded = np.load(tmp, allow_pickle=False)
        if isinstance(loaded, np.lib.npyio.NpzFile):
            with loaded:
                if sorted(loaded.files) != sorted(fields):
                    raise ValueError("entries differ")
                same = all(np.array_equal(loaded[k], v) for k, v in fields.items())
        else:
            same = np.array_equal(loaded, fields[None], equal_nan=True)
    except Exception as exc:  # a short file fails in many ways (EOFError, BadZipFile, ValueError)
        raise FlowlightError(f"{path}: the written file does not verify ({_short(exc)})") from None
    if not same:
        raise FlowlightError(f"{path}: the written file does not verify (its values read back differently)")


def _check_npz_members(path: Path) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Refuse, from the headers alone, members that would need pickle or more memory
    than there is, each or all together (a hostile or corrupt file must not allocate
    without bound). Returns {entry: (shape, dtype)}."""
    path = check_regular_file(path)
    free = available_memory()
    headers = {}
    total = 0
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            if len(members) > 64:
                raise FlowlightError(f"{path}: {len(members)} entries is not a scene file")
            for info in members:
                with archive.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    if version == (1, 0):
                        shape, _, dtype = np.lib.format.read_array_header_1_0(f)
                    else:
                        shape, _, dtype = np.lib.format.read_array_header_2_0(f)
                if dtype.hasobject:
                    raise FlowlightError(f"{path}: entry {info.filename} holds Python objects (refused: loading would run pickle)")
                size = dtype.itemsize * int(np.prod(shape, dtype=np.float64))
                total += size
                if size > free // 4 or total > free // 2:
                    raise FlowlightError(f"{path}: entry {info.filename} of shape {shape} is too large for this machine's memory")
                headers[info.filename.removesuffix(".npy")] = (tuple(shape), dtype)
    except FlowlightError:
        raise
    except Exception as exc:
        raise FlowlightError(f"{path}: not a readable scene file ({_short(exc)})") from None
    return headers


def read_scene_file(path) -> Scene:
    """Read a scene file written by :func:`save_scene`; never unpickles."""
    path = Path(path)
    _check_npz_members(path)
    try:
        archive = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise FlowlightError(f"{path}: no such file") from None
    except Exception as exc:
        raise FlowlightError(f"{path}: not a readable scene file ({_short(exc)})") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise FlowlightError(f"{path}: not a scene file (a plain .npy array)")
    with archive:
        keys = set(archive.files)
        if "format" not in keys or "transmittance" not in keys:
            raise FlowlightError(f"{path}: not a flowlight scene file (no 'format' and 'transmittance' entries)")
        unknown = keys - _SCENE_KEYS
        if unknown:
            raise FlowlightError(f"{path}: unknown entries {', '.join(sorted(unknown))}")
        try:
            fields = {k: archive[k] for k in keys}
        except Exception as exc:
            raise FlowlightError(f"{path}: corrupt scene file ({_short(exc)})") from None
    if fields["format"].shape != () or str(fields["format"]) != FORMAT_NAME:
        raise FlowlightError(f"{path}: format is {str(fields['format'])[:40]!r}, not {FORMAT_NAME!r}")
    version = fields.get("version")
    if version is None or version.shape != () or version.dtype.kind not in "iu" or int(version) != FORMAT_VERSION:
        shown = "missing" if version is None else f"{_short(repr(version.tolist()))[:40]} ({version.dtype})"
        raise FlowlightError(f"{path}: scene format version {shown} is not {FORMAT_VERSION}")
    name = str(fields.get("name", np.array(path.stem)))
    try:
        return Scene(
            transmittance=fields["transmittance"],
            emission=fields.get("emission"),
            axis_transmittance=fields.get("axis_transmittance"),
            emitter_cells=fields.get("emitter_cells"),
            emitter_colours=fields.get("emitter_colours"),
            albedo=fields.get("albedo"),
            name=name,
        )
    except FlowlightError as exc:
        raise FlowlightError(f"{path}: {exc}") from None


def _short(exc: Exception) -> str:
    return " ".join(str(exc).split())[:200] or type(exc).__name__


def _source_text(source) -> str:
    if not isinstance(source, (str, os.PathLike)):
        raise FlowlightError(f"scene: {source!r} is not a path or builtin:NAME")
    text = os.fspath(source)
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    if not text.strip():
        raise FlowlightError("scene: the path is empty (give an image, a .npz scene file, a folder of slices or builtin:NAME)")
    return text


def _source_path(text: str) -> Path:
    """The path of a scene source, if it is a folder or a regular file."""
    path = Path(text)
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return check_regular_file(path)  # names the problem: no such file, a dangling link
    if stat.S_ISDIR(mode):
        return path
    return check_regular_file(path)


def load_scene(source, intensity: float = DEFAULT_INTENSITY, channels: int | None = None) -> Scene:
    """Any scene source: ``builtin:NAME``, a ``.npz`` scene file, a painted image,
    a multi-page image or a folder of painted slices. ``intensity`` scales painted
    lights; ``channels`` forces 1 or 3 (grey scenes become RGB). Anything that is not a
    regular file or a folder (a FIFO, a device) is refused, never waited on."""
    text = _source_text(source)
    intensity = check_intensity(intensity)
    if channels is not None and channels not in (1, 3):
        raise FlowlightError(f"channels: {channels!r} is not 1 or 3")
    if text.startswith("builtin:"):
        scene = builtin_scene(text[len("builtin:") :])
    else:
        path = _source_path(text)
        if path.is_dir():
            scene = load_slices(path, intensity, channels)
        elif path.suffix.lower() == ".npz":
            scene = read_scene_file(path)
        else:
            scene = load_painting(path, intensity, channels)
    if channels is not None and channels != scene.channels:
        scene = scene.with_channels(channels)
    return scene


# --------------------------------------------------------------------------- light out
def light_channel_names(channels: int) -> tuple[str, ...]:
    return ("Y",) if channels == 1 else ("R", "G", "B")


def _as_light(path: Path, light) -> np.ndarray:
    try:
        light = np.asarray(light)
    except (TypeError, ValueError) as exc:
        raise FlowlightError(f"light: not an array ({_short(exc)})") from None
    if light.dtype == bool or not (np.issubdtype(light.dtype, np.floating) or np.issubdtype(light.dtype, np.integer)):
        raise FlowlightError(f"light: dtype {light.dtype} is not a real number type")
    if light.ndim not in (3, 4) or light.shape[-1] not in (1, 3) or min(light.shape) < 1:
        raise FlowlightError(
            f"light: shape {light.shape} is not a light field, grid + (C,) with a 2D or 3D grid and C = 1 or 3"
        )
    return light


def save_light(path, light: np.ndarray) -> None:
    """Write a light field ``grid + (C,)``: ``.npy`` exactly; ``.exr`` as float (half for
    float16), a 3D volume as the atlas with ``flowlight:shape`` and ``flowlight:cols`` in
    the metadata. Written atomically and read back before it replaces ``path``."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".npy", ".exr"):
        raise FlowlightError(f"{path}: light fields are written as .exr or .npy")
    light = _as_light(path, light)
    if suffix == ".npy":
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.save(f, light, allow_pickle=False)
            _verify_arrays(tmp, path, {None: light})
        return
    attributes = {"flowlight:shape": ",".join(map(str, light.shape[:-1]))}
    pixels = light
    if light.ndim == 4:
        cols = atlas_columns(light.shape[0])
        attributes["flowlight:cols"] = str(cols)
        pixels = to_atlas(light, cols)
    write_image(path, pixels, attributes=attributes, channel_names=light_channel_names(light.shape[-1]))


def load_light(path) -> np.ndarray:
    """Read a light field written by :func:`save_light` (3D atlases back to volumes)."""
    path = Path(path)
    if path.suffix.lower() == ".npy":
        try:
            return np.load(path, allow_pickle=False)
        except Exception as exc:
            raise FlowlightError(f"{path}: not a readable .npy array ({_short(exc)})") from None
    shape = image_attribute(path, "flowlight:shape")
    cols = image_attribute(path, "flowlight:cols")
    pixels = read_image(path)
    if shape:
        dims = tuple(int(v) for v in str(shape).split(","))
        if len(dims) == 3:
            return from_atlas(pixels, dims, int(cols) if cols else None)
    return pixels


def describe_source(source) -> str:
    """A short label for a scene source, for summaries."""
    text = str(source)
    return text[len("builtin:") :] if text.startswith("builtin:") else Path(text).stem


__all__ = [
    "load_scene",
    "save_scene",
    "read_scene_file",
    "load_painting",
    "load_slices",
    "scene_from_pixels",
    "save_light",
    "load_light",
]
