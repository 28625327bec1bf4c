"""Light propagation volumes: DESIGN.md's second model, its constants and its host parts.

The rule is fixed in DESIGN.md ("Light propagation volumes"), its weights derived in
``docs/lpv.md``. Here: the constants from their closed forms (:func:`constants`, with
the exact face integrals of ``faces="exact"``), the validated settings of a run
(:class:`LpvConfig`), the injection every backend adds
(:func:`injection`, with :func:`directional_from_faces` for lit wall faces), the light a
backend reports (:func:`readout`), and the exact operator and steady state in float64
(:func:`lpv_matrix`, :func:`injection_matrix`, :func:`lpv_steady_state`) for tests and
the study, with the geometry volume's occlusion where the config asks for it.

Coefficients are planar, shape ``(C, d + 1) + grid`` on the devices and in the
reference, ordered (v0, vx, vy[, vz]) by world axis; numpy axis k is world axis d-1-k.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from flowlight.model.arrays import checked_array
from flowlight.model.config import (
    BoundaryNames, FlowConfig, check_grid_kind, kernel_reach, neighbourhood, padded_shape,
)
from flowlight.model.errors import FlowlightError
from flowlight.model.geometry import check_occlusion, transmission_for
from flowlight.model.scene import Scene
from flowlight.model.steady import check_convergent

PRECISIONS = ("float32", "float64")
FACE_KERNEL = {2: 4, 3: 6}
FACES = ("centre", "exact")
"""How the flux onto a face is taken (DESIGN.md "Exact face integrals"): ``centre``, the
paper's solid angle times the intensity towards the face centre; ``exact``, the integral
of the two-band intensity over the face's solid angle."""


@lru_cache(maxsize=None)
def constants(dims: int, faces: str = "centre") -> dict[str, float]:
    """The rule's constants in float64 from their closed forms (docs/lpv.md):

    ``wF``, ``wS`` the solid angles (2D: plane angles) of the front and each side face of
    the destination seen from the source centre; ``c00``, ``c0a``, ``ca0``, ``caa``,
    ``ctt`` the five propagation weights; ``Y0``, ``Y1`` the basis' constants; ``K0`` =
    1 / Y0 (isotropic injection) and ``K1`` (a lit face's directional injection).

    ``faces="exact"`` replaces c0a, caa and ctt by their exact face integrals and adds
    the first moments ``GF`` (front face, along the travel), ``GSa`` and ``GSt`` (a side
    face, along the travel and across it towards the face)."""
    if faces not in FACES:
        raise FlowlightError(f"faces: {faces!r} is not one of {', '.join(FACES)}")
    out = _centre_constants(dims)
    if faces == "exact":
        out = {**out, **_exact_face_constants(dims)}
    return out


def _exact_face_constants(dims: int) -> dict[str, float]:
    """The first moments of the far faces, the integrals of w over each face's solid
    angle (docs/lpv.md, "Exact face integrals"), and the three weights made from them."""
    pi, atan, sqrt = math.pi, math.atan, math.sqrt
    if dims == 3:
        front = 4.0 / sqrt(10.0) * atan(1.0 / sqrt(10.0))
        near = 2.0 * sqrt(2.0) * atan(1.0 / sqrt(2.0))  # the near face's cone: front + 4 sides
        along = (near - front) / 4.0
        across = 3.0 / sqrt(10.0) * atan(1.0 / sqrt(10.0)) + atan(3.0 / sqrt(2.0)) / sqrt(2.0) - sqrt(2.0) * atan(1.0 / sqrt(2.0))
        return {"GF": front, "GSa": along, "GSt": across, "c0a": sqrt(6.0) * atan(1.0 / sqrt(2.0)) / (2.0 * pi),
                "caa": front / (2.0 * pi), "ctt": across / pi}
    front = 2.0 / sqrt(10.0)
    along = 1.0 / sqrt(2.0) - 1.0 / sqrt(10.0)
    across = 3.0 / sqrt(10.0) - 1.0 / sqrt(2.0)
    return {"GF": front, "GSa": along, "GSt": across, "c0a": 1.0 / pi, "caa": front / 4.0, "ctt": across / 2.0}


@lru_cache(maxsize=None)
def _centre_constants(dims: int) -> dict[str, float]:
    pi = math.pi
    if dims == 3:
        front = 4.0 * math.atan(1.0 / (3.0 * math.sqrt(11.0)))
        side = pi / 6.0 - math.atan(1.0 / (3.0 * math.sqrt(11.0)))
        return {
            "wF": front,
            "wS": side,
            "c00": 1.0 / 6.0,
            "c0a": math.sqrt(3.0) / (4.0 * pi) * (front + 8.0 * side / math.sqrt(5.0)),
            "ca0": front / (2.0 * pi * math.sqrt(3.0)),
            "caa": front / (2.0 * pi),
            "ctt": side / (pi * math.sqrt(5.0)),
            "Y0": 1.0 / (2.0 * math.sqrt(pi)),
            "Y1": math.sqrt(3.0) / (2.0 * math.sqrt(pi)),
            "K0": 2.0 * math.sqrt(pi),
            "K1": 4.0 * math.sqrt(pi / 3.0),
        }
    if dims == 2:
        front = 2.0 * math.atan(1.0 / 3.0)
        side = math.atan(0.5)
        return {
            "wF": front,
            "wS": side,
            "c00": 0.25,
            "c0a": (front + 4.0 * side / math.sqrt(5.0)) / (pi * math.sqrt(2.0)),
            "ca0": front / (4.0 * math.sqrt(2.0)),
            "caa": front / 4.0,
            "ctt": side / (2.0 * math.sqrt(5.0)),
            "Y0": 1.0 / math.sqrt(2.0 * pi),
            "Y1": 1.0 / math.sqrt(pi),
            "K0": math.sqrt(2.0 * pi),
            "K1": pi**1.5 / 2.0,
        }
    raise FlowlightError(f"dims: {dims} is not 2 or 3")


@dataclass(frozen=True)
class LpvConfig(BoundaryNames):
    """How a scene's light propagates under the LPV rule: its free parameters."""

    dims: int
    """2 or 3: the dimension of the scene's grid."""
    channels: int
    """1 (grey) or 3 (linear RGB)."""
    boundary: str | tuple[float, ...] = "dark"
    """``dark`` (0 outside), ``clamp`` (the nearest edge cell's coefficients) or sky values
    (isotropic light of that mean intensity), one per channel."""
    precision: str = "float32"
    """``float32`` (default) or ``float64``; float16 storage is not offered for the LPV."""
    faces: str = "centre"
    """``centre`` (default, the paper's face-centre sampling) or ``exact`` (the exact face
    integrals): which propagation weights the rule uses (DESIGN.md)."""
    occlusion: str = "cell"
    """``cell`` (default: the transmittance of the cell the light enters) or ``geometry``
    (that and the directional geometry volume at the face it crosses, DESIGN.md
    "Occlusion, the geometry volume"; :mod:`flowlight.model.geometry`)."""
    offsets: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        check_grid_kind(self.dims, self.channels)
        if self.faces not in FACES:
            raise FlowlightError(f"faces: {self.faces!r} is not one of {', '.join(FACES)} for the lpv model")
        check_occlusion(self.occlusion)
        if self.precision not in PRECISIONS:
            raise FlowlightError(
                f"precision: {self.precision!r} is not one of {', '.join(PRECISIONS)} for the lpv model "
                "(its coefficients are signed, and float16 storage would lose the direction first)"
            )
        # The flow's validation of the boundary, shared.
        flow = FlowConfig(self.dims, self.channels, kernel=FACE_KERNEL[self.dims], boundary=self.boundary)
        object.__setattr__(self, "boundary", flow.boundary)
        object.__setattr__(self, "offsets", neighbourhood(self.dims, FACE_KERNEL[self.dims]))
        u0 = self.sky_coefficient()
        if u0 is not None and not np.isfinite(u0).all():
            worst = max(self.sky)
            raise FlowlightError(
                f"boundary: sky {worst:g} is beyond what the lpv model holds in {self.precision}: its coefficient "
                f"u0 = K0 * sky (K0 = {float(self.weight('K0')):.6g}) overflows; lower the sky"
            )

    # What the rule derives from the settings --------------------------------------
    @property
    def halo(self) -> int:
        """Cells of halo the engines pad the coefficients with: 1 (the face kernel)."""
        return kernel_reach(self.offsets)

    @property
    def coefficients(self) -> int:
        """d + 1: coefficients per channel (4 in 3D, 3 in 2D)."""
        return self.dims + 1

    @property
    def compute_dtype(self) -> np.dtype:
        return np.dtype(self.precision)

    @property
    def storage_dtype(self) -> np.dtype:
        return np.dtype(self.precision)

    @property
    def self_weight(self) -> float:
        """0: the LPV has no centre weight (for code that reads the flow's field)."""
        return 0.0

    @property
    def kernel(self) -> int:
        """The face neighbourhood it reads: 4 (2D) or 6 (3D)."""
        return FACE_KERNEL[self.dims]

    def weight(self, name: str):
        """A constant of :func:`constants` rounded once to the working precision."""
        return self.compute_dtype.type(constants(self.dims, self.faces)[name])

    def sky_coefficient(self) -> np.ndarray | None:
        """u0 = K0 * sky per channel, each product rounded once (None without a sky)."""
        if self.sky is None:
            return None
        dtype = self.compute_dtype
        with np.errstate(over="ignore"):  # an overflow is inf, which the config refuses by name
            return np.array([dtype.type(v) * self.weight("K0") for v in self.sky], dtype)

    def flow_config(self) -> FlowConfig:
        """The flow's config with the same neighbours and boundary: the convergence check
        and the memory estimate are shared with it (DESIGN.md)."""
        return FlowConfig(self.dims, self.channels, kernel=self.kernel, boundary=self.boundary, precision=self.precision)

    def describe(self) -> str:
        boundary = "sky:" + ",".join(f"{v:g}" for v in self.sky) if self.sky else self.boundary
        return (f"lpv {boundary} {self.precision}" + (" exact faces" if self.faces == "exact" else "")
                + (" geometry occlusion" if self.occlusion == "geometry" else ""))


def lpv_bytes(shape, channels: int, itemsize: int, axis: bool, geometry: bool = False) -> int:
    """What a simulation of this size holds on the host, counted as
    :func:`flowlight.model.limits.simulation_bytes` counts the flow's: two padded
    coefficient buffers, the injection, the transmittance and (optionally) the axis
    transmittance, the light read back (float64) and the convergence checks made before
    the first step (the flow's, 16 bytes a cell); with ``geometry`` (the geometry volume)
    its Phi (2d values a cell), the injection again with a halo and one state of scratch."""
    dims = len(shape)
    cells = int(np.prod(shape))
    padded = int(np.prod(padded_shape(tuple(shape), 1)))  # the face kernel's halo
    coefficients = channels * (dims + 1)
    held = itemsize * (2 * coefficients * padded + coefficients * cells + cells + (dims * cells if axis else 0))
    if geometry:
        held += itemsize * (2 * dims * cells + coefficients * padded + coefficients * cells)
    return held + cells * channels * 8 + cells * 16


# ---------------------------------------------------------------------- injection
def directional_from_faces(shape, channels: int, open_cells, normals, values) -> np.ndarray:
    """D of DESIGN.md: for each open cell and numpy axis k, the sum of +-b over its lit
    faces along k (the sign of the face's normal), float64 in list order.

    ``open_cells`` flat cell indices (n,), ``normals`` (n, d) unit axis vectors in
    (x, y[, z]) order pointing into the open cell, ``values`` (n, C) the faces' b.
    Returns grid + (C, d), numpy axis order."""
    shape = tuple(shape)
    dims = len(shape)
    cells = int(np.prod(shape))
    open_cells = np.asarray(open_cells, np.int64)
    normals = np.asarray(normals, np.float64).reshape(-1, dims)
    values = np.asarray(values, np.float64).reshape(-1, channels)
    out = np.zeros((cells, channels, dims))
    for k in range(dims):
        sign = normals[:, dims - 1 - k]  # numpy axis k is world axis d-1-k
        along = sign != 0
        np.add.at(out[:, :, k], open_cells[along], values[along] * sign[along, None])
    return out.reshape(shape + (channels, dims))


def injection(scene: Scene, config: LpvConfig, directional: np.ndarray | None = None) -> np.ndarray:
    """J, planar ``(C, d + 1) + grid`` in the working precision: ``J0 = K0 * E`` and,
    with ``directional`` D (grid + (C, d)), ``J[1 + a] = K1 * D_k`` for numpy axis k,
    world axis a = d-1-k; each a product rounded once (DESIGN.md)."""
    dtype = config.compute_dtype
    dims = scene.dims
    out = np.zeros((scene.channels, dims + 1) + scene.shape, dtype)
    emission = np.moveaxis(scene.dense_emission(), -1, 0).astype(dtype)
    np.multiply(config.weight("K0"), emission, out=out[:, 0])
    if directional is not None:
        d = checked_array("directional", directional, shape=scene.shape + (scene.channels, dims), dims=dims,
                          expected="the grid, channels and axes")
        d = np.moveaxis(d.astype(dtype), (-2, -1), (0, 1))  # (C, d) + grid
        for k in range(dims):
            np.multiply(config.weight("K1"), d[:, k], out=out[:, dims - k])
    return out


def readout(coefficients: np.ndarray, config: LpvConfig) -> np.ndarray:
    """The light DESIGN.md's LPV reports, L = Y0 * v0, from planar coefficients
    ``(C, d + 1) + grid``; returns grid + (C,) in the storage dtype."""
    dtype = config.compute_dtype
    v0 = np.asarray(coefficients)[:, 0].astype(dtype)
    return np.moveaxis(config.weight("Y0") * v0, 0, -1).astype(config.storage_dtype)


def isotropic(light: np.ndarray, config: LpvConfig) -> np.ndarray:
    """Planar coefficients of isotropic light whose mean intensity is ``light``
    (grid + (C,)): v0 = K0 * L, the rest 0."""
    dtype = config.compute_dtype
    light = np.moveaxis(np.asarray(light).astype(dtype), -1, 0)
    out = np.zeros((light.shape[0], config.coefficients) + light.shape[1:], dtype)
    np.multiply(config.weight("K0"), light, out=out[:, 0])
    return out


# ---------------------------------------------------------------------- exact operator
def propagation_blocks(dims: int, faces: str = "centre") -> dict[tuple[int, ...], np.ndarray]:
    """For each face offset o (the source at c + o), the (d+1) x (d+1) float64 matrix
    that takes the source's coefficients to the destination's (before occlusion)."""
    c = constants(dims, faces)
    out = {}
    for o in neighbourhood(dims, FACE_KERNEL[dims]):
        k = next(i for i, step in enumerate(o) if step)
        sg = -o[k]
        a = 1 + (dims - 1 - k)
        m = np.zeros((dims + 1, dims + 1))
        m[0, 0] = c["c00"]
        m[0, a] = sg * c["c0a"]
        m[a, 0] = sg * c["ca0"]
        m[a, a] = c["caa"]
        for t in range(1, dims + 1):
            if t != a:
                m[t, t] = c["ctt"]
        out[o] = m
    return out


def lpv_matrix(scene: Scene, config: LpvConfig) -> tuple[sp.csr_matrix, np.ndarray]:
    """P (float64) on one channel's state, ordered (coefficient, cell), and the boundary's
    constant contribution b (C, (d+1) * cells): V' = P V + b + J, or with the geometry
    volume ``V' = P V + b + (I + Q) J`` (Q: :func:`injection_matrix`), P then taking each
    face's Phi (in float64) on the light it reads, the boundary's included."""
    phi = _face_transmission(scene, config)
    return _propagation(scene, config, phi, inside_only=False)


def injection_matrix(scene: Scene, config: LpvConfig) -> sp.csr_matrix | None:
    """Q (float64): with ``occlusion="geometry"`` the injection's free first step, the part
    of ``j + Phi (u - j)`` that J adds, ``(1 - Phi) P`` over the sources inside the grid (J
    is 0 outside it); None under the cell rule (Q = 0)."""
    phi = _face_transmission(scene, config)
    if phi is None:
        return None
    return _propagation(scene, config, 1.0 - phi, inside_only=True)[0]


def _face_transmission(scene: Scene, config: LpvConfig) -> np.ndarray | None:
    if config.occlusion != "geometry":
        return None
    return transmission_for(scene.transmittance, np.float64)


def _propagation(scene: Scene, config: LpvConfig, phi, inside_only: bool) -> tuple[sp.csr_matrix, np.ndarray]:
    """The propagation with occlusion, each face offset's block scaled per destination by
    T (and A) and, where ``phi`` is given ((2d,) + grid), by its Phi; ``inside_only``: the
    sources inside the grid only (no clamp, no sky)."""
    shape = scene.shape
    dims = scene.dims
    n = scene.cells
    m = dims + 1
    t = scene.transmittance.astype(np.float64).ravel()
    idx = np.arange(n).reshape(shape)
    rows, cols, vals = [], [], []
    b = np.zeros((scene.channels, m * n))
    sky = None if inside_only else config.sky
    for index, (o, block) in enumerate(propagation_blocks(dims, config.faces).items()):
        k = next(i for i, step in enumerate(o) if step)
        coords = list(np.indices(shape))
        coords[k] = coords[k] + o[k]
        inside = (coords[k] >= 0) & (coords[k] < shape[k])
        factor = t.reshape(shape).copy()
        if scene.axis_transmittance is not None:
            factor = factor * scene.axis_transmittance[..., k].astype(np.float64)
        if phi is not None:
            factor = factor * phi[index]
        coords[k] = np.clip(coords[k], 0, shape[k] - 1)
        source = idx[tuple(coords)]
        live = np.ones(shape, bool) if config.boundary == "clamp" and not inside_only else inside
        dest = idx[live]
        src = source[live]
        f = factor[live]
        for i in range(m):
            for j in range(m):
                if block[i, j]:
                    rows.append(i * n + dest)
                    cols.append(j * n + src)
                    vals.append(block[i, j] * f)
        if sky is not None:
            outside = ~inside
            for ch, value in enumerate(sky):
                u0 = constants(dims)["K0"] * value
                for i in range(m):
                    b[ch, i * n + idx[outside]] += block[i, 0] * u0 * factor[outside]
    matrix = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(m * n, m * n)
    )
    return matrix, b


# Above this many unknowns a 3D system is solved iteratively: a sparse LU of (I - P) fills
# in badly in 3D (measured: 12^3 1.4 s, 16^3 11 s, 24^3 200 s), BiCGSTAB takes about a
# second at 33^3 to a residual of 1e-12.
DIRECT_3D_UNKNOWNS = 8192
ITERATIVE_RTOL = 1e-12


def lpv_steady_state(scene: Scene, config: LpvConfig, directional: np.ndarray | None = None) -> np.ndarray:
    """The exact fixed point of the LPV iteration in float64: planar coefficients
    ``(C, d + 1) + grid``, with the geometry volume ``V = (I - P)^-1 (b + (I + Q) J)``
    (:func:`lpv_matrix`, :func:`injection_matrix`). Raises where the flow's convergence
    check refuses the scene.

    2D systems and small 3D ones (up to :data:`DIRECT_3D_UNKNOWNS` unknowns) are solved
    directly; larger 3D ones by BiCGSTAB to a relative residual of
    :data:`ITERATIVE_RTOL` (a FlowlightError if it does not get there)."""
    check_convergent(scene, config.flow_config())
    exact = LpvConfig(config.dims, config.channels, config.boundary, "float64", faces=config.faces,
                      occlusion=config.occlusion)
    matrix, b = lpv_matrix(scene, exact)
    j = injection(scene, exact, directional).reshape(scene.channels, -1)
    free = injection_matrix(scene, exact)
    if free is not None:
        j = j + np.stack([free @ j[ch] for ch in range(scene.channels)])
    system = (sp.identity(matrix.shape[0], format="csc") - matrix).tocsc()
    rhs = [j[ch] + b[ch] for ch in range(scene.channels)]
    if scene.dims == 3 and matrix.shape[0] > DIRECT_3D_UNKNOWNS:
        system = system.tocsr()
        out = []
        for r in rhs:
            x, info = spla.bicgstab(system, r, rtol=ITERATIVE_RTOL, atol=0.0, maxiter=100 * max(scene.shape) ** 2)
            residual = float(np.abs(system @ x - r).max() / max(np.abs(r).max(), 1e-300))
            if info != 0 or not residual <= 1e3 * ITERATIVE_RTOL:
                raise FlowlightError(f"lpv steady state: BiCGSTAB stopped at a relative residual of {residual:.2e} (info {info})")
            out.append(x)
        out = np.stack(out)
    else:
        solve = spla.factorized(system)
        out = np.stack([solve(r) for r in rhs])
    return out.reshape((scene.channels, scene.dims + 1) + scene.shape)
