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

import zipfile
from pathlib import Path

import numpy as np

from flowlight.model.atlas import atlas_columns, from_atlas, to_atlas
from flowlight.io.builtins import builtin_scene
from flowlight.model.errors import FlowlightError
from flowlight.io.files import atomic_path
from flowlight.model.limits import available_memory
from flowlight.io.images import image_attribute, image_spec, read_image, srgb_decode, write_image
from flowlight.model.scene import Scene

FORMAT_NAME = "flowlight-scene"
FORMAT_VERSION = 1
GREY_TOLERANCE = 2.0 / 255.0
"""A pixel whose channels differ by at most this (as stored, in [0, 1]) is grey."""
_SCENE_KEYS = {"format", "version", "name", "transmittance", "emission", "axis_transmittance", "emitter_cells", "emitter_colours", "albedo"}


# --------------------------------------------------------------------------- painted
def scene_from_pixels(pixels: np.ndarray, intensity: float = 1.0, channels: int | None = None, where: str = "image") -> tuple[np.ndarray, np.ndarray]:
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
    if channels is None:
        channels = 3 if emitter.any() else 1
    e = np.zeros((h, w, channels), np.float32)
    if emitter.any():
        if channels == 1:
            raise FlowlightError(f"{where}: has coloured lights, which need 3 channels")
        e[emitter] = srgb_decode(colour[emitter]).astype(np.float32) * np.float32(intensity)
    return t.astype(np.float32), e


def _check_intensity(intensity) -> float:
    try:
        value = float(intensity)
    except (TypeError, ValueError):
        raise FlowlightError(f"intensity: {intensity!r} is not a number") from None
    if not (np.isfinite(value) and value >= 0):
        raise FlowlightError(f"intensity: {intensity!r} is not a finite number >= 0")
    return value


def _sparse_if_few(scene: Scene) -> Scene:
    return scene.as_sparse() if scene.emitter_count * 8 < scene.cells else scene


def load_painting(path, intensity: float = 1.0, channels: int | None = None) -> Scene:
    """A 2D scene from an image, or a 3D one from a multi-page image (one page a slice)."""
    path = Path(path)
    intensity = _check_intensity(intensity)
    _, _, _, pages, _ = image_spec(path)
    if pages > 1:
        return load_slices([(path, page) for page in range(pages)], intensity, channels, name=path.stem)
    t, e = scene_from_pixels(read_image(path), intensity, channels, where=str(path))
    return _sparse_if_few(Scene(transmittance=t, emission=e, name=path.stem))


def load_slices(sources, intensity: float = 1.0, channels: int | None = None, name: str = "") -> Scene:
    """A 3D scene from painted slices: a folder of images, or (path, page) pairs."""
    intensity = _check_intensity(intensity)
    if isinstance(sources, (str, Path)):
        folder = Path(sources)
        files = sorted(p for p in folder.iterdir() if p.is_file() and not p.name.startswith("."))
        if not files:
            raise FlowlightError(f"{folder}: folder has no slice images")
        sources = [(p, 0) for p in files]
        name = name or folder.name
    slices = []
    for path, page in sources:
        pixels = read_image(path, page)
        slices.append((f"{path}" + (f" page {page}" if page else ""), pixels))
    shape = slices[0][1].shape[:2]
    for where, pixels in slices:
        if pixels.shape[:2] != shape:
            raise FlowlightError(f"{where}: slice is {pixels.shape[1]}x{pixels.shape[0]}, the first is {shape[1]}x{shape[0]}")
    has_colour = channels
    if has_colour is None:
        probe = [scene_from_pixels(p, intensity, None, where)[1].shape[-1] for where, p in slices]
        has_colour = max(probe)
    ts, es = zip(*(scene_from_pixels(p, intensity, has_colour, where) for where, p in slices))
    return _sparse_if_few(Scene(transmittance=np.stack(ts), emission=np.stack(es), name=name))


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


def _check_npz_members(path: Path) -> None:
    """Refuse, from the headers alone, members that would need pickle or more memory
    than there is (a hostile or corrupt file must not allocate without bound)."""
    free = available_memory()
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
                if size > free // 4:
                    raise FlowlightError(f"{path}: entry {info.filename} of shape {shape} is too large for this machine's memory")
    except FlowlightError:
        raise
    except FileNotFoundError:
        raise FlowlightError(f"{path}: no such file") from None
    except Exception as exc:
        raise FlowlightError(f"{path}: not a readable scene file ({_short(exc)})") from None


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
    if str(fields["format"]) != FORMAT_NAME:
        raise FlowlightError(f"{path}: format is {str(fields['format'])[:40]!r}, not {FORMAT_NAME!r}")
    version = fields.get("version")
    if version is None or version.shape != () or int(version) != FORMAT_VERSION:
        raise FlowlightError(f"{path}: scene format version {version!r} is not {FORMAT_VERSION}")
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


def load_scene(source, intensity: float = 1.0, channels: int | None = None) -> Scene:
    """Any scene source: ``builtin:NAME``, a ``.npz`` scene file, a painted image,
    a multi-page image or a folder of painted slices. ``intensity`` scales painted
    lights; ``channels`` forces 1 or 3 (grey scenes become RGB)."""
    text = str(source)
    if text.startswith("builtin:"):
        scene = builtin_scene(text[len("builtin:") :])
    else:
        path = Path(text)
        if path.is_dir():
            scene = load_slices(path, intensity, channels)
        elif path.suffix.lower() == ".npz":
            scene = read_scene_file(path)
        elif not path.exists():
            raise FlowlightError(f"{path}: no such file")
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
