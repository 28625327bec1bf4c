"""The GL backend (moderngl on Mesa llvmpipe through EGL) against the numpy reference.

Tolerances: float32 runs are bit-identical except where DESIGN.md allows
``SUBNORMAL_SLACK`` (llvmpipe may flush subnormals to zero). float16 storage is held
to the reference that rounds the stored light to half (nearest even) each iteration,
with the same tolerance and no more: the shader rounds to nearest even before the
store (llvmpipe itself truncates), so every half value is exact; a flushed float32
subnormal (< 2^-126) cannot move a half value, whose spacing is at least 2^-24.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flowlight import FlowConfig, Scene
from flowlight.model.atlas import atlas_shape, to_atlas
from flowlight.backends import get_backend
from flowlight.backends.gl import GLBackend, GLOptions, create_context
from flowlight.backends.reference import NumpyBackend
from flowlight.backends.gl.layout import GUTTER
from flowlight.model.config import KERNEL_SHAPES, KERNELS

# the kernels GL runs: those its one-texel gutters hold (test_kernels checks it refuses the others)
GL_KERNELS = {dims: tuple(k for k in kernels if KERNEL_SHAPES[dims][k][0] <= GUTTER) for dims, kernels in KERNELS.items()}
from flowlight.model.compare import SUBNORMAL_SLACK, compare
from flowlight.model.errors import BackendUnavailableError, FlowlightError, ResourceLimitError

from conftest import assert_same_light
from helpers import covering
from scenes_for_tests import config_for, random_scene, scene_strategy

SHAPES = {2: (9, 14), 3: (5, 4, 7)}  # nx % 4 != 0, and 5 slices on a 3x2 atlas


# ---------------------------------------------------------------------- fixtures
@pytest.fixture(autouse=True)
def no_gl_errors(gl_context):
    """Every test starts and ends with no pending GL error on the session context."""
    with gl_context:
        assert gl_context.error == "GL_NO_ERROR"
    yield
    with gl_context:
        assert gl_context.error == "GL_NO_ERROR"


@pytest.fixture
def make(gl_context):
    """make(scene, config, **options): a GL backend on the session context, released
    after the test."""
    made = []

    def build(scene, config, **options):
        backend = GLBackend(scene, config, GLOptions(context=gl_context, **options))
        made.append(backend)
        return backend

    yield build
    for backend in made:
        backend.release()


def reference(scene, config, iterations):
    ref = NumpyBackend(scene, config)
    ref.step(iterations)
    return ref


# The conformance vectors, both ways GL holds a scene, are tests/test_conformance.py's.


# ---------------------------------------------------------------------- the matrix
# dims x kernel x boundary x {axis, self_weight} x channels/packing x storage x emission
# x how the shader reads (imageLoad or texelFetch)
FACTORS = {
    "kernel": [(dims, kernel) for dims, kernels in GL_KERNELS.items() for kernel in kernels],
    "boundary": ["dark", "clamp", "sky"],
    "extra": ["axis", "sw"],
    "layout": [("grey", "packed"), ("grey", "unpacked"), ("rgb", "unpacked")],
    "storage": ["float32", "float16"],
    "emission": ["dense", "sparse"],
    "read": ["image_load", "texel_fetch"],
}


def _case_id(case):
    (dims, kernel), boundary, extra, (colour, packing), storage, emission, read = case
    return f"{dims}d-k{kernel}-{boundary}-{extra}-{colour}-{storage}-{emission}-{packing}-{read.replace('_', '')}"


# every combination of three factors' values (45 cases) after 1 iteration; after 1000,
# every factor's values (a few of those cases, sharing their compiled shader variants),
# and all 45 with FLOWLIGHT_SLOW=1
TRIPLES = covering(FACTORS, 3)
SINGLES = covering(FACTORS, 1, among=TRIPLES)
LONG = [pytest.param(case, id=_case_id(case), marks=() if case in SINGLES else pytest.mark.slow) for case in TRIPLES]


def _run_case(make, case, iterations, seed):
    (dims, kernel), boundary, extra, (colour, packing), storage, emission, read = case
    rng = np.random.default_rng(seed)
    channels = 1 if colour == "grey" else 3
    scene = random_scene(rng, SHAPES[dims], channels=channels, axis=extra == "axis", sparse=emission == "sparse")
    config = config_for(scene, kernel, boundary, self_weight=0.25 if extra == "sw" else 0.0, precision=storage)
    backend = make(
        scene,
        config,
        pack="on" if packing == "packed" else "off",
        emission="points" if emission == "sparse" else "texture",
        read=read,
    )
    backend.step(iterations)
    ref = reference(scene, config, iterations)
    assert_same_light(backend.read_light(), ref.read_light(), atol=SUBNORMAL_SLACK)
    assert_same_light(backend.read_previous(), ref.read_previous(), atol=SUBNORMAL_SLACK)


@pytest.mark.parametrize("case", TRIPLES, ids=[_case_id(c) for c in TRIPLES])
def test_matches_reference_after_one(make, case):
    _run_case(make, case, 1, seed=1)


@pytest.mark.parametrize("case", LONG)
def test_matches_reference_after_1000(make, case):
    _run_case(make, case, 1000, seed=2)


@settings(max_examples=12, deadline=None)
@given(
    scene=st.one_of(scene_strategy(2), scene_strategy(3)),
    data=st.data(),
)
def test_random_scenes_match_reference(gl_context, scene, data):
    kernel = data.draw(st.sampled_from(GL_KERNELS[scene.dims]), label="kernel")
    boundary = data.draw(st.sampled_from(("dark", "clamp", "sky")), label="boundary")
    self_weight = data.draw(st.sampled_from((0.0, 0.3)), label="self_weight")
    pack = data.draw(st.sampled_from(("off", "on") if scene.channels == 1 else ("off",)), label="pack")
    read = data.draw(st.sampled_from(("image_load", "texel_fetch")), label="read")
    texels = data.draw(st.sampled_from((2, 4)), label="texels")
    iterations = data.draw(st.integers(1, 40), label="iterations")
    config = config_for(scene, kernel, boundary, self_weight=self_weight)
    options = GLOptions(context=gl_context, pack=pack, read=read, texels=texels)
    with GLBackend(scene, config, options) as backend:
        backend.step(iterations)
        assert_same_light(backend.read_light(), reference(scene, config, iterations).read_light(), atol=SUBNORMAL_SLACK)


# ---------------------------------------------------------------------- emission
@pytest.mark.parametrize(
    "dims,channels,pack,storage",
    [(2, 1, "on", "float32"), (2, 3, "off", "float32"), (3, 1, "on", "float32"), (3, 1, "off", "float16"), (2, 1, "off", "float16")],
    ids=["2d-grey-packed", "2d-rgb", "3d-grey-packed", "3d-grey-half", "2d-grey-half"],
)
def test_points_and_texture_give_the_same_bits(make, dims, channels, pack, storage):
    rng = np.random.default_rng(7)
    scene = random_scene(rng, SHAPES[dims], channels=channels, emitters=12)
    config = config_for(scene, 8 if dims == 2 else 18, "sky", precision=storage)
    texture = make(scene, config, pack=pack, emission="texture")
    points = make(scene.as_sparse(), config, pack=pack, emission="points")
    texture.step(200)
    points.step(200)
    a, b = texture.read_light(), points.read_light()
    assert a.tobytes() == b.tobytes(), str(compare(a, b))
    assert "points" in points.describe() and "emission texture" in texture.describe()


def test_scene_without_emitters_stays_dark(make):
    scene = Scene.empty((6, 9))
    backend = make(scene, FlowConfig(dims=2, channels=1, boundary="dark"))
    backend.step(10)
    assert not backend.read_light().any()


# ---------------------------------------------------------------------- precision
def test_half_storage_long_run_matches_rounding_reference(make):
    """float16 storage stalls short of the steady state; every stored value is the
    reference's round-to-nearest-even half (tolerance: none beyond the subnormal
    rule, see the module docstring)."""
    rng = np.random.default_rng(3)
    scene = random_scene(rng, (16, 21), emitters=5)
    config = config_for(scene, 4, "clamp", self_weight=0.1, precision="float16")
    backend = make(scene, config, pack="on")
    backend.step(600)
    light = backend.read_light()
    assert light.dtype == np.float16
    assert_same_light(light, reference(scene, config, 600).read_light(), atol=SUBNORMAL_SLACK)


def test_subnormal_rule(make):
    """Light that fades into float32's subnormal range: DESIGN.md allows a difference
    of at most 2^-120 where the backend flushes subnormals (llvmpipe may)."""
    t = np.full((6, 40), 0.05, np.float32)
    e = np.zeros((6, 40, 1), np.float32)
    e[3, 0] = 1e-30
    scene = Scene(transmittance=t, emission=e)
    config = FlowConfig(dims=2, channels=1, kernel=4, boundary="dark")
    backend = make(scene, config, pack="off")
    backend.step(60)
    expected = reference(scene, config, 60).read_light()
    tiny = np.finfo(np.float32).tiny
    assert ((expected > 0) & (expected < tiny)).any(), "the scene should produce subnormals"
    assert_same_light(backend.read_light(), expected, atol=SUBNORMAL_SLACK)


def test_float64_is_unavailable(gl_context):
    scene = Scene.empty((4, 4))
    with pytest.raises(BackendUnavailableError, match="float64"):
        GLBackend(scene, FlowConfig(dims=2, channels=1, precision="float64"), GLOptions(context=gl_context))


# ---------------------------------------------------------------------- scene edits
@pytest.mark.parametrize("dims,pack", [(2, "on"), (2, "off"), (3, "on"), (3, "off")], ids=["2d-packed", "2d-unpacked", "3d-packed", "3d-unpacked"])
def test_scene_edits_keep_the_light(make, dims, pack):
    rng = np.random.default_rng(11)
    scene = random_scene(rng, SHAPES[dims], emitters=4)
    config = config_for(scene, 4 if dims == 2 else 26, "sky", self_weight=0.2)
    backend = make(scene, config, pack=pack)
    ref = NumpyBackend(scene, config)
    wall = scene.transmittance.copy()
    wall[..., 2] = 0.0
    edits = [
        scene.replace(transmittance=wall),
        scene.replace(transmittance=wall, axis_transmittance=rng.uniform(0, 1, scene.shape + (dims,)).astype(np.float32)),
        scene.as_sparse(),  # a different form, emission and axis changed back
        scene.replace(emission=scene.dense_emission() * np.float32(3.0)),
    ]
    for edit in edits:
        backend.step(17)
        ref.step(17)
        backend.update_scene(edit)
        ref.update_scene(edit)
    backend.step(23)
    ref.step(23)
    assert_same_light(backend.read_light(), ref.read_light(), atol=SUBNORMAL_SLACK)


def test_write_light_and_previous(make):
    rng = np.random.default_rng(5)
    scene = random_scene(rng, (7, 10), channels=3)
    config = config_for(scene, 8, "clamp")
    backend = make(scene, config)
    start = rng.uniform(0, 2, scene.shape + (3,)).astype(np.float32)
    backend.write_light(start)
    assert_same_light(backend.read_light(), start)
    backend.step(1)
    assert_same_light(backend.read_previous(), start)
    ref = NumpyBackend(scene, config)
    ref.write_light(start)
    ref.step(1)
    assert_same_light(backend.read_light(), ref.read_light())
    with pytest.raises(FlowlightError, match="light"):
        backend.write_light(start[..., :1])


# ---------------------------------------------------------------------- the atlas
@pytest.mark.parametrize(
    "nz,pack",
    [(1, "on"), (2, "on"), (3, "off"), (5, "on"), (7, "on"), (10, "off"), (17, "on")],
    ids=lambda v: f"nz{v}" if isinstance(v, int) else {"on": "packed", "off": "unpacked"}[v],
)
def test_uneven_slice_counts(make, nz, pack):
    rng = np.random.default_rng(nz)
    scene = random_scene(rng, (nz, 3, 9), emitters=4)
    config = config_for(scene, 26, "clamp", self_weight=0.1)
    backend = make(scene, config, pack=pack)
    backend.step(30)
    expected = reference(scene, config, 30).read_light()
    assert_same_light(backend.read_light(), expected, atol=SUBNORMAL_SLACK)
    assert backend.read_atlas().shape[:2] == atlas_shape((nz, 3, 9))[:2]


@pytest.mark.parametrize("pack", ["on", "off"], ids=["packed", "unpacked"])
def test_atlas_read_back(make, pack):
    rng = np.random.default_rng(9)
    scene = random_scene(rng, (7, 5, 6), emitters=6)
    config = config_for(scene, 18, "sky")
    backend = make(scene, config, pack=pack)
    backend.step(25)
    expected = to_atlas(reference(scene, config, 25).read_light())
    atlas = backend.read_atlas()
    assert atlas.shape == (3 * 5, 3 * 6, 1)
    assert_same_light(atlas, expected, atol=SUBNORMAL_SLACK)
    assert not atlas[2 * 5 :, 6:].any(), "the tiles past the last slice are 0"
    assert atlas[:5, :6].tobytes() == backend.read_light()[0].tobytes()  # slice 0 top left
    assert atlas[10:, :6].tobytes() == backend.read_light()[6].tobytes()  # slice 6, tile row 2


def test_atlas_beyond_max_texture_size_is_refused(gl_context):
    limit = int(gl_context.info["GL_MAX_TEXTURE_SIZE"])
    # 4 slices on a 2x2 atlas: 2 * (limit // 2 + 1) rows of texels
    scene = Scene.empty((4, limit // 2 + 1, 1))
    with pytest.raises(ResourceLimitError, match="GL_MAX_TEXTURE_SIZE"):
        GLBackend(scene, FlowConfig(dims=3, channels=1), GLOptions(context=gl_context, pack="off"))
    flat = Scene.empty((limit + 1, 2))
    with pytest.raises(ResourceLimitError, match="GL_MAX_TEXTURE_SIZE"):
        GLBackend(flat, FlowConfig(dims=2, channels=1), GLOptions(context=gl_context, pack="off"))


# ---------------------------------------------------------------------- contexts, options
def test_existing_context_is_used_and_left_open(gl_context):
    scene = random_scene(np.random.default_rng(1), (6, 8))
    config = config_for(scene, 4, "dark")
    backend = GLBackend(scene, config, GLOptions(context=gl_context))
    assert backend.ctx is gl_context
    backend.step(5)
    backend.release()
    with gl_context:  # still usable: a texture round trip (a texture() call never returns None)
        values = np.arange(4, dtype=np.float32) + 0.5
        texture = gl_context.texture((2, 2), 1, values.tobytes(), dtype="f4")
        assert np.frombuffer(texture.read(), np.float32).tolist() == values.tolist()
        texture.release()


def test_default_context_is_headless_egl(gl_context):
    scene = random_scene(np.random.default_rng(2), (6, 8), channels=3)
    config = config_for(scene, 8, "sky")
    with get_backend("gl")(scene, config) as backend:
        assert backend.ctx is not gl_context
        # made the way the session's context is (headless EGL), so on the same renderer,
        # and describe() names the renderer of the context it computes in
        renderer = backend.ctx.info["GL_RENDERER"]
        assert renderer == gl_context.info["GL_RENDERER"]
        assert backend.describe().startswith(f"gl: {renderer}, ")
        backend.step(9)
        backend.finish()
        assert_same_light(backend.read_light(), reference(scene, config, 9).read_light(), atol=SUBNORMAL_SLACK)


def test_no_context_is_a_clear_error(monkeypatch):
    import moderngl

    def fail(**kwargs):
        raise Exception("eglInitialize failed")

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    with pytest.raises(BackendUnavailableError, match="EGL"):
        create_context()


@pytest.mark.parametrize("case", [c for c in TRIPLES if c[-1] == "texel_fetch"][:6], ids=_case_id)
def test_glsl_400_shaders(make, monkeypatch, case):
    """The backend takes GL 4.0 contexts: with texelFetch the shaders compile and agree
    as #version 400 (llvmpipe offers 4.5, so the prelude is forced here)."""
    import weakref

    import flowlight.backends.gl.context as gl
    from flowlight import resources

    # the prelude is looked up by the program cache (gl.context); a cache of its own
    # for this test, so that every program is built here, and every source recorded
    monkeypatch.setattr(gl, "glsl_prelude", lambda version_code: "#version 400")
    monkeypatch.setattr(gl, "_PROGRAMS", weakref.WeakKeyDictionary())
    sources, glsl = [], resources.glsl
    monkeypatch.setattr(resources, "glsl", lambda *a, **k: sources.append(glsl(*a, **k)) or sources[-1])
    _run_case(make, case, 20, seed=4)
    assert len(sources) == 4 and all(s.startswith("#version 400\n") for s in sources)


GL_IMAGE_2D, GL_SAMPLER_2D = 0x904D, 0x8B5E

# (shape, channels, storage, dense emitters, options) and what the backend must choose,
# derived by hand from the documented rules (GLOptions): pack "auto" packs a grey
# scene >= 8 cells wide; texels None is 4 in 2D, 2 in 3D; emission "auto" draws points
# where emitters are fewer than one texel in eight; read "auto" is imageLoad on GL >= 4.3
# (the session context has 4.5). Texture sizes: a tile is tile_w + 2 texels wide
# (tile_w = ceil(nx / 4) packed, else nx), padded to a multiple of the texels per
# fragment, ny + 2 high; 3D has nz + 2 tiles on ceil(sqrt(nz + 2)) columns; each of the
# `texels` textures holds every texels-th column.
DESCRIBE_CASES = [
    pytest.param(
        (9, 14), 1, "float32", False, {},
        # tile 4 + 2 = 6 -> 8 wide, 11 high; 4 textures of 2 columns
        dict(packed=True, texels=4, points=True, image_load=True, size=(2, 11)),
        "gl: {renderer}, 4x 2x11 float32 textures, 4 cells/texel, 4 texels/fragment, emitters as points, imageLoad",
        id="2d-grey-auto",
    ),
    pytest.param(
        (9, 14), 3, "float16", False, dict(texels=2, emission="texture", read="texel_fetch"),
        # rgb is never packed: tile 14 + 2 = 16 wide, 2 textures of 8 columns
        dict(packed=False, texels=2, points=False, image_load=False, size=(8, 11)),
        "gl: {renderer}, 2x 8x11 half textures, 1 cell/texel, 2 texels/fragment, emission texture, texelFetch",
        id="2d-rgb-half-explicit",
    ),
    pytest.param(
        (5, 4, 7), 1, "float32", False, {},
        # nx 7 < 8: unpacked; tile 7 + 2 = 9 -> 10 wide, 6 high; 7 tiles on 3 x 3
        dict(packed=False, texels=2, points=True, image_load=True, size=(15, 18)),
        "gl: {renderer}, 2x 15x18 float32 textures, 1 cell/texel, 2 texels/fragment, emitters as points, imageLoad, atlas 3x3 tiles",
        id="3d-grey-auto",
    ),
    pytest.param(
        (5, 4, 9), 1, "float16", True, dict(pack="on", texels=4),
        # tile 3 + 2 = 5 -> 8 wide; 3 x 3 tiles: 24 x 18 texels, 4 textures of 6 columns;
        # 180 emitters >= 432 / 8: the emission texture
        dict(packed=True, texels=4, points=False, image_load=True, size=(6, 18)),
        "gl: {renderer}, 4x 6x18 half textures, 4 cells/texel, 4 texels/fragment, emission texture, imageLoad, atlas 3x3 tiles",
        id="3d-grey-half-packed-dense",
    ),
]


@pytest.mark.parametrize("shape,channels,storage,dense,options,chosen,text", DESCRIBE_CASES)
def test_describe_names_what_is_in_force(make, gl_context, shape, channels, storage, dense, options, chosen, text):
    """describe() names the context's renderer and the choices really in force: checked
    against the rules above and against the GL objects the backend made (textures,
    their size and format, the shader's uniform type, the emitters' point lists)."""
    rng = np.random.default_rng(3)
    if dense:
        scene = Scene(transmittance=np.ones(shape, np.float32), emission=rng.uniform(0.5, 2, shape + (channels,)).astype(np.float32))
    else:
        scene = random_scene(rng, shape, channels=channels, emitters=3)
    backend = make(scene, config_for(scene, 4 if len(shape) == 2 else 6, "dark", precision=storage), **options)
    with gl_context:
        light = backend._light.textures[backend._light.current]
        assert len(light) == chosen["texels"]
        assert {(t.size, t.components, t.dtype) for t in light} == {
            (chosen["size"], 4 if chosen["packed"] or channels == 3 else 1, "f2" if storage == "float16" else "f4")
        }
        assert backend._program["light_0"].gl_type == (GL_IMAGE_2D if chosen["image_load"] else GL_SAMPLER_2D)
        assert bool(backend._points_vaos) == chosen["points"]
    assert backend.describe() == text.format(renderer=gl_context.info["GL_RENDERER"])


@pytest.mark.parametrize(
    "options,field",
    [
        ({"pack": "sideways"}, "pack"),
        ({"emission": "smoke"}, "emission"),
        ({"read": "sample"}, "read"),
        ({"context": "window"}, "context"),
        ({"texels": 3}, "texels"),
    ],
    ids=["pack", "emission", "read", "context", "texels"],
)
def test_options_are_validated(options, field):
    with pytest.raises(FlowlightError, match=field):
        GLOptions(**options)


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("texels", [2, 4])
def test_texels_per_fragment_give_the_same_bits(make, dims, texels):
    rng = np.random.default_rng(11)
    scene = random_scene(rng, SHAPES[dims], emitters=5)
    config = config_for(scene, 8 if dims == 2 else 26, "clamp", self_weight=0.3)
    backend = make(scene, config, texels=texels)
    assert backend.layout.phases == texels and f"{texels} texels/fragment" in backend.describe()
    backend.step(30)
    assert backend.read_light().tobytes() == reference(scene, config, 30).read_light().tobytes()


def test_texels_choice(make):
    flat = random_scene(np.random.default_rng(4), (6, 16))
    volume = random_scene(np.random.default_rng(4), (3, 6, 16))
    assert make(flat, config_for(flat, 4, "dark")).layout.phases == 4
    assert make(volume, config_for(volume, 6, "dark")).layout.phases == 2


def test_packing_choice(make):
    grey = random_scene(np.random.default_rng(4), (6, 16))
    rgb = grey.with_channels(3)
    assert make(grey, config_for(grey, 4, "dark")).layout.packed
    assert not make(grey, config_for(grey, 4, "dark"), pack="off").layout.packed
    assert not make(rgb, config_for(rgb, 4, "dark")).layout.packed
    with pytest.raises(FlowlightError, match="pack"):
        make(rgb, config_for(rgb, 4, "dark"), pack="on")


def test_registry_names_the_gl_backend():
    assert get_backend("gl") is GLBackend
