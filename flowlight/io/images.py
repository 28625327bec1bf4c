"""All image input and output, through OpenImageIO.

- :func:`read_image` reads any format OpenImageIO reads, as float32 ``(h, w, c)`` with
  values as stored (8-bit 200 reads 200/255), refusing absurd sizes before reading;
- :func:`write_image` writes PNG (8-bit), EXR (float or half) and the rest atomically;
- :func:`preview` turns HDR light into a display image by one of the tone curves of
  :mod:`flowlight.io.tone` (:func:`tone_map`, :func:`auto_exposure`, re-exported here):
  the log curve by default, the linear ``1 - exp(-x)`` one with ``tone="linear"``, then
  8 bits. Solid cells without emission are drawn in a slate wall colour so the walls
  stay visible.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from pathlib import Path

import numpy as np

from flowlight.model.atlas import to_atlas
from flowlight.model.errors import FlowlightError
from flowlight.io.files import atomic_path, failure
from flowlight.model.limits import available_memory
from flowlight.io.tone import DEFAULT_TONE, MAX_EXPOSURE, auto_exposure, auto_stops, check_tone, srgb_decode, srgb_encode, tone_map  # noqa: F401 (re-exported)

WALL_COLOUR = np.array([0.16, 0.18, 0.24], np.float32)  # display space
MAX_IMAGE_CHANNELS = 16


@contextlib.contextmanager
def _captured_stderr():
    """Collect what C libraries (libpng, libtiff) print to fd 2 while OpenImageIO
    works, so a bad file gives one clean error line instead of library chatter."""
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def _oiio():
    import OpenImageIO as oiio

    return oiio


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _error_text(source=None) -> str:
    """OpenImageIO's last error (of ``source``, or global) as one line; a corrupt file
    can make even the error text undecodable."""
    try:
        text = source.geterror() if source is not None else _oiio().geterror()
    except UnicodeDecodeError:
        return "corrupt file"
    return _one_line(text)


def _open_input(path: Path, what: str = "cannot read as an image"):
    """An OpenImageIO ImageInput for ``path`` (call inside :func:`_captured_stderr`)."""
    inp = _oiio().ImageInput.open(str(path))
    if inp is None:
        raise FlowlightError(f"{path}: {what} ({_error_text() or 'unknown format'})")
    return inp


MAX_PAGES = 4096
"""The most pages (slices) a multi-page image may have: a 3D scene of more slices is
refused from the headers, before any page is decoded."""


def check_regular_file(path) -> Path:
    """``path``, if it is a regular file (after symbolic links); a FIFO, a device, a
    socket or a folder would block or mislead a reader, so each is refused by name."""
    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        if os.path.islink(path):
            raise FlowlightError(f"{path}: a symbolic link to {os.readlink(path)}, which does not exist") from None
        raise FlowlightError(f"{path}: no such file") from None
    except OSError as exc:
        raise FlowlightError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(mode):
        kind = {stat.S_IFIFO: "a FIFO", stat.S_IFSOCK: "a socket", stat.S_IFCHR: "a device", stat.S_IFBLK: "a device", stat.S_IFDIR: "a folder"}.get(stat.S_IFMT(mode), "not a file")
        raise FlowlightError(f"{path}: not a regular file ({kind})")
    return path


def _check_size(path: Path, width: int, height: int, channels: int, where: str = "") -> None:
    if width < 1 or height < 1:
        raise FlowlightError(f"{path}{where}: image has no pixels ({width}x{height})")
    if channels < 1 or channels > MAX_IMAGE_CHANNELS:
        raise FlowlightError(f"{path}{where}: image has {channels} channels (flowlight reads 1 to {MAX_IMAGE_CHANNELS})")


def page_specs(path) -> list[tuple[int, int, int]]:
    """(width, height, channels) of every page (subimage), from the headers, in one
    pass over the file; more than :data:`MAX_PAGES` pages are refused."""
    path = check_regular_file(path)
    with _captured_stderr():
        inp = _open_input(path)
        try:
            spec = inp.spec()
            specs = [(spec.width, spec.height, spec.nchannels)]
            while inp.seek_subimage(len(specs), 0):
                if len(specs) == MAX_PAGES:
                    raise FlowlightError(f"{path}: has more than {MAX_PAGES} pages (flowlight reads at most {MAX_PAGES} slices)")
                spec = inp.spec()
                specs.append((spec.width, spec.height, spec.nchannels))
            return specs
        except FlowlightError:
            raise
        except (UnicodeDecodeError, RuntimeError, ValueError) as exc:
            raise FlowlightError(f"{path}: corrupt image header ({type(exc).__name__})") from None
        finally:
            inp.close()


def image_spec(path):
    """(width, height, channels, subimages, channel names) of an image, without reading pixels."""
    path = check_regular_file(path)
    specs = page_specs(path)
    with _captured_stderr():
        inp = _open_input(path)
        try:
            names = tuple(inp.spec().channelnames)
        finally:
            inp.close()
    width, height, channels = specs[0]
    return width, height, channels, len(specs), names


def image_attribute(path, name: str):
    """One metadata attribute of an image's first subimage (None where it has none)."""
    path = check_regular_file(path)
    with _captured_stderr():
        inp = _open_input(path)
        try:
            return inp.spec().getattribute(name)
        finally:
            inp.close()


def _decode(inp, path: Path, page: int, where: str) -> np.ndarray:
    spec = inp.spec()
    try:
        pixels = inp.read_image(page, 0, 0, spec.nchannels, "float")
    except (UnicodeDecodeError, RuntimeError, ValueError) as exc:
        raise FlowlightError(f"{path}{where}: cannot read the pixels ({type(exc).__name__})") from None
    error = _error_text(inp)
    if pixels is None or error:
        raise FlowlightError(f"{path}{where}: cannot read the pixels ({error or _error_text() or 'truncated or corrupt'})")
    pixels = np.asarray(pixels, dtype=np.float32)
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    if pixels.ndim == 4:  # deep or volume images are not paintings
        raise FlowlightError(f"{path}{where}: a volume or deep image cannot be read as a painting")
    return pixels


def _check_memory(path: Path, pixels: int, channels: int, what: str) -> None:
    needed = pixels * channels * 4 * 3
    if pixels > 2**31 - 1 or needed > available_memory():
        raise FlowlightError(f"{path}: {what} with {channels} channels is too large for this machine's memory")


def read_image(path, subimage: int = 0) -> np.ndarray:
    """Pixels as float32 ``(h, w, c)``, values as stored (integers scaled to [0, 1]);
    the size is checked from the header before anything is decoded."""
    path = check_regular_file(path)
    with _captured_stderr():
        inp = _open_input(path)
        try:
            if subimage and not inp.seek_subimage(subimage, 0):
                raise FlowlightError(f"{path}: has no subimage {subimage + 1}")
            spec = inp.spec()
            _check_size(path, spec.width, spec.height, spec.nchannels)
            _check_memory(path, spec.width * spec.height, spec.nchannels, f"a {spec.width}x{spec.height} image")
            return _decode(inp, path, subimage, "")
        except (UnicodeDecodeError, RuntimeError) as exc:
            raise FlowlightError(f"{path}: corrupt image header ({type(exc).__name__})") from None
        finally:
            inp.close()


def read_pages(path) -> list[np.ndarray]:
    """Every page of a multi-page image, each as :func:`read_image` gives it, decoded in
    one pass (linear in the page count); all sizes checked from the headers first."""
    path = check_regular_file(path)
    specs = page_specs(path)
    for page, (w, h, c) in enumerate(specs):
        _check_size(path, w, h, c, f" page {page}")
    _check_memory(path, sum(w * h for w, h, _ in specs), max(c for _, _, c in specs), f"{len(specs)} pages of {specs[0][0]}x{specs[0][1]}")
    pages = []
    with _captured_stderr():
        inp = _open_input(path)
        try:
            for page in range(len(specs)):
                if page and not inp.seek_subimage(page, 0):
                    raise FlowlightError(f"{path}: cannot seek to page {page}")
                pages.append(_decode(inp, path, page, f" page {page}" if page else ""))
        except (UnicodeDecodeError, RuntimeError) as exc:
            raise FlowlightError(f"{path}: corrupt image header ({type(exc).__name__})") from None
        finally:
            inp.close()
    return pages


# Formats that hold what write_image gives them exactly: what is read back must equal it.
# The others (GIF's palette, JPEG) are checked for their size and a clean read only.
LOSSLESS_SUFFIXES = {".png", ".exr", ".tif", ".tiff", ".bmp", ".tga", ".pnm", ".ppm", ".pgm", ".npy"}


def _as_pixels(path: Path, pixels) -> np.ndarray:
    try:
        pixels = np.ascontiguousarray(pixels)
    except (TypeError, ValueError) as exc:
        raise FlowlightError(f"{path}: pixels are not an array ({_one_line(str(exc))[:120]})") from None
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    if pixels.ndim != 3:
        raise FlowlightError(f"{path}: pixels of shape {pixels.shape} are not (height, width, channels)")
    h, w, c = pixels.shape
    if h < 1 or w < 1 or not 1 <= c <= MAX_IMAGE_CHANNELS:
        raise FlowlightError(f"{path}: pixels of shape {pixels.shape} are not an image (1 to {MAX_IMAGE_CHANNELS} channels, at least 1x1)")
    if pixels.dtype == bool or not (np.issubdtype(pixels.dtype, np.floating) or np.issubdtype(pixels.dtype, np.integer)):
        raise FlowlightError(f"{path}: pixels of dtype {pixels.dtype} are not numbers")
    if pixels.dtype not in (np.uint8, np.float16):
        pixels = pixels.astype(np.float32)
    return pixels


def _write_pixels(tmp: Path, path: Path, pixels: np.ndarray, attributes, channel_names) -> None:
    """Write ``pixels`` to ``tmp`` through OpenImageIO, checking every error it
    records (its ``write_image`` returns True even when the disk is full)."""
    oiio = _oiio()
    oiio.geterror()  # clear what an earlier call left, so only this write's errors count
    h, w, c = pixels.shape
    fmt = {np.dtype(np.uint8): "uint8", np.dtype(np.float16): "half"}.get(pixels.dtype, "float")
    out = oiio.ImageOutput.create(str(tmp))
    if out is None:
        raise FlowlightError(f"{path}: OpenImageIO cannot write this format ({_error_text() or 'unknown suffix'})")
    spec = oiio.ImageSpec(w, h, c, fmt)
    if channel_names:
        spec.channelnames = tuple(channel_names)
    suffix = path.suffix.lower()
    if c in (2, 4) and suffix in (".png", ".tga"):
        spec.attribute("oiio:UnassociatedAlpha", 1)  # store colours as given, not divided by alpha
    if suffix in (".tif", ".tiff") and not any(str(k).lower().startswith("exif:") for k in (attributes or {})):
        spec.attribute("tiff:write_exif", 0)  # none to write; libtiff reports a failure for the empty directory
    for key, value in (attributes or {}).items():
        spec.attribute(key, value)
    with _captured_stderr():
        if not out.open(str(tmp), spec):
            error = _error_text(out) or _error_text()
            raise FlowlightError(f"{path}: cannot write ({error or 'cannot open'})")  # never write after a failed open
        ok = out.write_image(pixels)
        error = _error_text(out) if out.has_error else ""
        closed = out.close()
        error = error or (_error_text(out) if out.has_error else "") or _error_text()
    if not ok or not closed or error:
        raise FlowlightError(f"{path}: cannot write ({error or 'the writer failed'})")


_INTEGER_LEVELS = {"uint8": (np.uint8, 255), "uint16": (np.uint16, 65535)}


def _as_stored(pixels: np.ndarray, fmt: str) -> np.ndarray:
    """The values a file of format ``fmt`` holds for ``pixels``: floats written into an
    8- or 16-bit file are clamped to [0, 1] and rounded to the nearest level, as
    OpenImageIO converts them."""
    if fmt in _INTEGER_LEVELS and pixels.dtype != _INTEGER_LEVELS[fmt][0]:
        dtype, top = _INTEGER_LEVELS[fmt]
        if pixels.dtype == np.uint8:
            return (pixels.astype(np.uint32) * (top // 255)).astype(dtype)
        return np.floor(np.clip(pixels.astype(np.float64), 0.0, 1.0) * top + 0.5).astype(dtype)
    return pixels if pixels.dtype == np.uint8 else pixels.astype(np.float32)


def _verify_written(tmp: Path, path: Path, pixels: np.ndarray) -> None:
    """Read the file back: its size, and for lossless formats every value, must be what
    was written. A short or damaged file is refused before it replaces anything."""
    h, w, c = pixels.shape
    config = _oiio().ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)  # the values as stored
    with _captured_stderr():
        inp = _oiio().ImageInput.open(str(tmp), config)
        if inp is None:
            raise FlowlightError(f"{path}: the written file does not verify (cannot be read back: {_error_text() or 'unknown'})")
        try:
            spec = inp.spec()
            stored = str(spec.format)  # what the file holds: uint8, uint16, half, float ...
            fmt = stored if stored in _INTEGER_LEVELS else ("uint8" if pixels.dtype == np.uint8 else "float")
            back = inp.read_image(0, 0, 0, spec.nchannels, fmt)
            error = _error_text(inp) if inp.has_error else ""
        except (UnicodeDecodeError, RuntimeError, ValueError) as exc:
            back, error = None, type(exc).__name__
        finally:
            inp.close()
    if back is None or error:
        raise FlowlightError(f"{path}: the written file does not verify (reading it back failed: {error or 'truncated'})")
    back = np.asarray(back)
    if back.ndim == 2:
        back = back[:, :, None]
    if (spec.width, spec.height) != (w, h) or (path.suffix.lower() in LOSSLESS_SUFFIXES and spec.nchannels != c):
        raise FlowlightError(f"{path}: the written file does not verify (it reads back as {spec.width}x{spec.height}x{spec.nchannels}, not {w}x{h}x{c})")
    if path.suffix.lower() in LOSSLESS_SUFFIXES:
        expected = _as_stored(pixels, fmt)
        if not np.array_equal(back.reshape(expected.shape), expected, equal_nan=expected.dtype != np.uint8):
            raise FlowlightError(f"{path}: the written file does not verify (its pixels read back differently)")


def write_image(path, pixels: np.ndarray, *, attributes: dict | None = None, channel_names=None) -> None:
    """Write ``(h, w, c)`` pixels atomically; uint8 pixels write 8-bit, float16 half,
    other numbers float32 (for formats that hold them). The file is read back and
    checked before it replaces ``path``; on any failure ``path`` is left as it was and
    :class:`FlowlightError` names it. Inside :func:`flowlight.io.files.all_or_nothing`
    the rename waits for the rest of the set."""
    path = Path(path)
    pixels = _as_pixels(path, pixels)
    with atomic_path(path) as tmp:
        try:
            _write_pixels(tmp, path, pixels, attributes, channel_names)
            _verify_written(tmp, path, pixels)
        except FlowlightError:
            _check_room(tmp, path, pixels.nbytes)
            raise


_FULL_ERRORS = (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)
ROOM_PROBE = 256 * 2**20
"""The most bytes :func:`_check_room` reserves to learn whether a failed write had room."""


def _check_room(tmp: Path, path: Path, needed: int) -> None:
    """After a write of ``needed`` bytes of pixels to ``tmp`` failed, whether it failed
    for want of room: OpenImageIO's writers do not say (a PNG on a full disk is an
    empty file that reads back as "Not a PNG file"), so the room is reserved for the
    temporary (``posix_fallocate``, at most :data:`ROOM_PROBE` bytes); where the file
    system refuses it (full, a quota, the process's file size limit) the error says
    so, naming ``path`` (:func:`flowlight.io.files.failure`)."""
    try:
        fd = os.open(tmp, os.O_WRONLY)
    except OSError:
        return
    try:
        os.posix_fallocate(fd, 0, max(1, min(int(needed), ROOM_PROBE)))
    except OSError as exc:
        if exc.errno in _FULL_ERRORS:
            raise failure(path, exc) from None
    finally:
        os.close(fd)


def picture_attributes(box) -> dict:
    """The attributes :func:`write_image` stores for an annotated picture whose picture
    sits at ``box`` (x, y, width, height) on its canvas."""
    from flowlight.io.annotate import PICTURE_ATTRIBUTE

    return {PICTURE_ATTRIBUTE: " ".join(str(int(v)) for v in box)}


def picture_box_of(path, shape=None) -> tuple[int, int, int, int] | None:
    """The picture's box (x, y, width, height) that an annotated image's
    ``flowlight:picture`` attribute names, or None where it has none. A value that is
    not four whole numbers naming a box of at least 1x1 inside the image (``shape``
    (h, w, ...), else read from the header) is refused with one line."""
    from flowlight.io.annotate import PICTURE_ATTRIBUTE

    path = Path(path)
    box = image_attribute(path, PICTURE_ATTRIBUTE)
    if box is None:
        return None
    text = _one_line(str(box))
    parts = text.split()
    if shape is None:
        width, height, _ = page_specs(path)[0]
    else:
        height, width = shape[:2]
    if len(parts) == 4 and all(p.isascii() and p.isdigit() for p in parts):
        x, y, w, h = (int(p) for p in parts)
        if w >= 1 and h >= 1 and x + w <= width and y + h <= height:
            return x, y, w, h
    raise FlowlightError(f"{path}: its {PICTURE_ATTRIBUTE} attribute {text[:60]!r} is not a box 'x y width height' "
                         f"of whole numbers inside the {width}x{height} image")


def check_not_picture(path) -> None:
    """Refuse a flowlight picture where a painting is wanted: an image whose
    ``flowlight:picture`` attribute says it is a preview that ``flowlight run --png`` or
    ``flowlight render`` wrote (the light, with a title, a colour bar and a legend: as a
    painting, thousands of lamps)."""
    from flowlight.io.annotate import PICTURE_ATTRIBUTE

    if image_attribute(path, PICTURE_ATTRIBUTE) is not None:
        raise FlowlightError(f"{path}: this is a flowlight picture (the light that a run or a render wrote, with its title, colour bar "
                             "and legend), not a painting; load the painting, scene file or builtin:NAME it was made from instead")


def read_picture(path) -> np.ndarray:
    """The picture of an annotated PNG (:mod:`flowlight.io.annotate`) without its title,
    colour bar and legend: the box its ``flowlight:picture`` attribute names
    (:func:`picture_box_of`: a bad one is refused), as :func:`read_image` reads it; the
    whole image where it has no such attribute (an image flowlight did not annotate)."""
    pixels = read_image(path)
    box = picture_box_of(path, pixels.shape)
    if box is None:
        return pixels
    x, y, w, h = box
    return pixels[y : y + h, x : x + w]


def verify_image(path, shape=None) -> tuple[int, int, int]:
    """Check that ``path`` is an image that reads back whole (every pixel decodes);
    return (height, width, channels). Raises :class:`FlowlightError` naming the file
    otherwise. ``shape`` (h, w) or (h, w, c), where given, must match. For a program that
    must not overwrite a file it cannot read (an autosave), and to check one it wrote."""
    path = Path(path)
    pixels = read_image(path)
    if shape is not None and tuple(pixels.shape[: len(shape)]) != tuple(shape):
        raise FlowlightError(f"{path}: image is {'x'.join(map(str, pixels.shape))}, expected {'x'.join(map(str, shape))}")
    return pixels.shape


# --------------------------------------------------------------------------- preview
def preview(light: np.ndarray, transmittance: np.ndarray | None = None, emission=None, exposure="auto", scale=None, *, title: str | None = None, source: str | None = None, annotate: bool = True, tone: str = DEFAULT_TONE):
    """:func:`preview_picture`'s image alone (for a picture shown, not written)."""
    return preview_picture(light, transmittance, emission, exposure, scale, title=title, source=source, annotate=annotate, tone=tone)[0]


def preview_picture(light: np.ndarray, transmittance: np.ndarray | None = None, emission=None, exposure="auto", scale=None, *, title: str | None = None, source: str | None = None, annotate: bool = True, tone: str = DEFAULT_TONE):
    """``(image, attributes)``: an 8-bit RGB display image of a 2D field or a 3D volume
    (laid out as the atlas), tone-mapped by the curve ``tone`` (:mod:`flowlight.io.tone`:
    ``log`` by default, its range from the light, ``linear``; ``exposure="auto"``: from
    the nonzero light), enlarged by whole pixels to about 512 wide (the grid's
    aspect kept). Cells without emission are blended towards :data:`WALL_COLOUR` by
    their occlusion (solid walls in the wall colour, a grey partial wall of
    transmittance T mixed T of its light, as the paint demo shows them); atlas tiles
    past the last slice are hatched.

    With ``annotate`` (the default: a picture for people) the image gets ``title``
    above it (None: one that says what the grid is, after ``source``, the scene's name,
    where given), the colour bar of the exposure and
    a legend below it, and on an atlas the z index of every tile
    (:func:`flowlight.io.annotate.annotate`); the picture itself sits at
    :func:`flowlight.io.annotate.picture_box`, and ``attributes`` (for
    :func:`write_image`) name that box (:func:`picture_attributes`), so that
    :func:`read_picture` finds the picture and a scene load refuses the file.
    ``annotate=False`` gives the picture alone, one block of ``scale`` x ``scale``
    pixels per cell, and no attributes."""
    from flowlight.io import annotate as labels

    light = np.asarray(light)
    volume_shape = light.shape[:3] if light.ndim == 4 else None
    empty = None
    if volume_shape is not None:
        light = to_atlas(light)
        transmittance = None if transmittance is None else to_atlas(transmittance)
        emission = None if emission is None else to_atlas(emission)
        empty = ~to_atlas(np.ones(volume_shape, bool))
    if light.shape[-1] == 1:
        light = np.repeat(light, 3, axis=-1)
    check_tone(tone)
    if isinstance(exposure, str) and exposure == "auto":
        exposure = auto_exposure(light, tone=tone)
    stops = auto_stops(light)
    display = tone_map(light, exposure, tone, stops)
    if transmittance is not None:
        openness = np.clip(np.asarray(transmittance, np.float32), 0.0, 1.0)
        dark = np.ones(openness.shape, bool) if emission is None else ~np.asarray(emission).any(axis=-1)
        blend = np.where(dark, openness, 1.0)[..., None]
        display = WALL_COLOUR + (display - WALL_COLOUR) * blend
    if scale is None:
        scale = int(max(1, min(16, -(-512 // display.shape[1]))))
    if empty is not None and empty.any():
        big = np.repeat(np.repeat(empty, scale, axis=0), scale, axis=1)
        pattern = labels.hatch(*big.shape)
    if scale > 1:
        display = np.repeat(np.repeat(display, scale, axis=0), scale, axis=1)
    if empty is not None and empty.any():
        display[big] = pattern[big]
    picture = np.round(np.clip(display, 0.0, 1.0) * 255.0).astype(np.uint8)
    if not annotate:
        return picture, {}
    legend = []
    if transmittance is not None:
        shown = dark & (empty is None or ~empty)
        if (shown & (openness == 0)).any():
            legend.append(("wall", WALL_COLOUR))
        if (shown & (openness > 0) & (openness < 1)).any():
            legend.append(("partial wall: the wall colour mixed in by 1 - T", (WALL_COLOUR + 0.7) / 2))
    tiles = None
    if volume_shape is not None:
        nz, ny, nx = volume_shape
        columns = display.shape[1] // (nx * scale)
        tiles = labels.Tiles(columns, nx * scale, ny * scale, nz)
        if empty.any():
            legend.append(("no slice", "hatch"))
    if title is None:
        grid = "x".join(str(n) for n in (light.shape[1::-1] if volume_shape is None else volume_shape[::-1]))
        title = (f"{source}: " if source else "") + f"light, {grid} cells" + (", one tile per z slice" if volume_shape is not None else "")
    canvas = labels.annotate(picture, title, float(exposure), tone_map=tone_map, tone=tone, stops=stops, legend=legend, tiles=tiles)
    return canvas, picture_attributes(labels.picture_box(picture.shape[1], picture.shape[0]))
