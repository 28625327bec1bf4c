"""The lpv's exact face integrals (``LpvConfig(faces="exact")``, DESIGN.md "Exact face
integrals", docs/lpv.md): the first moments of the far faces checked by an independent
numerical integration, the three weights rebuilt face by face from them, DESIGN.md's
float32 values, the step's stability, and the option's reach into the engines.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from flowlight import Scene
from flowlight.backends.lpv import get_lpv_backend
from flowlight.model.errors import FlowlightError
from flowlight.model.lpv import LpvConfig, constants, lpv_matrix, propagation_blocks

# Gauss-Legendre nodes on [-1/2, 1/2]: the integrands are smooth on each face
NODES, WEIGHTS = (x / 2 for x in np.polynomial.legendre.leggauss(64))


def moments_3d(centre, du, dv):
    """(solid angle, integral of w over it) of the unit square centre + a du + b dv,
    |a|, |b| <= 1/2, seen from the origin: dOmega = |n . p| / |p|^3 dA."""
    a, b = np.meshgrid(NODES, NODES, indexing="ij")
    p = np.asarray(centre, float)[:, None, None] + np.multiply.outer(du, a) + np.multiply.outer(dv, b)
    r = np.sqrt((p**2).sum(axis=0))
    n = np.cross(du, dv)
    d_omega = np.abs(np.tensordot(n, p, 1)) / r**3 * np.outer(WEIGHTS, WEIGHTS)
    return d_omega.sum(), (p / r * d_omega).sum(axis=(1, 2))


def moments_2d(centre, du):
    """(plane angle, integral of w over it) of the unit segment centre + a du, |a| <= 1/2."""
    p = np.asarray(centre, float)[:, None] + np.multiply.outer(du, NODES)
    r = np.sqrt((p**2).sum(axis=0))
    n = np.array([-du[1], du[0]])
    d_theta = np.abs(n @ p) / r**2 * WEIGHTS
    return d_theta.sum(), (p / r * d_theta).sum(axis=1)


def far_faces(dims):
    """(normal n_f, solid angle, first moment) of the five (2D: three) far faces of the
    cell one step along +x from a source at the origin, by numerical integration."""
    e = np.eye(dims)
    out = []
    for t_axis, side in [(0, 0)] + list(itertools.product(range(1, dims), (-1, 1))):
        if t_axis == 0:
            normal, centre = e[0], 1.5 * e[0]
        else:
            normal, centre = side * e[t_axis], e[0] + 0.5 * side * e[t_axis]
        spans = [e[i] for i in range(dims) if not normal[i]]
        angle, moment = moments_3d(centre, *spans) if dims == 3 else moments_2d(centre, *spans)
        out.append((normal, angle, moment))
    return out


def test_first_moments_integrated_over_the_faces():
    """The closed forms of docs/lpv.md against the numerical integrals (and the issue's
    four-digit figures): front 0.3874 (centre sampling 0.4007), a side face 0.3384 along
    the travel (0.3787) and 0.2194 across it (0.1894); 2D 0.6325, 0.3909, 0.2416."""
    for dims, figures in ((3, (0.3874, 0.3384, 0.2194)), (2, (0.6325, 0.3909, 0.2416))):
        c = constants(dims, "exact")
        faces = far_faces(dims)
        (_, wf, front), (_, ws, side) = faces[0], faces[2]  # the front face, the side face at +y
        assert wf == pytest.approx(c["wF"], abs=1e-12) and ws == pytest.approx(c["wS"], abs=1e-12)
        assert front[0] == pytest.approx(c["GF"], abs=1e-12)
        assert side[0] == pytest.approx(c["GSa"], abs=1e-12)
        assert side[1] == pytest.approx(c["GSt"], abs=1e-12)
        assert np.abs(front[1:]).max() < 1e-14 and np.abs(side[2:]).max(initial=0.0) < 1e-14
        assert (round(c["GF"], 4), round(c["GSa"], 4), round(c["GSt"], 4)) == figures
    assert round(constants(3)["wF"], 4) == 0.4007
    assert (round(constants(3)["wS"] * 2 / math.sqrt(5), 4), round(constants(3)["wS"] / math.sqrt(5), 4)) == (0.3787, 0.1894)


def basis(dims, w):
    y0, y1 = (1 / (2 * math.sqrt(math.pi)), math.sqrt(3) / (2 * math.sqrt(math.pi))) if dims == 3 else (
        1 / math.sqrt(2 * math.pi), 1 / math.sqrt(math.pi))
    return y0, y1


def lobe(dims, n):
    """A unit-flux clamped-cosine lobe about n on the basis (docs/lpv.md's closed form)."""
    if dims == 3:
        return np.concatenate([[1 / (2 * math.sqrt(math.pi))], n / math.sqrt(3 * math.pi)])
    return np.concatenate([[1 / math.sqrt(2 * math.pi)], math.sqrt(math.pi) / 4 * n])


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_exact_weights_rebuilt_face_by_face(dims):
    """Flux onto each far face, integral of I = Y0 u0 + Y1 u . w over the face's angle, that is
    ``Y0 Omega_f u0 + Y1 m_f . u``, re-emitted as a lobe about n_f: the exact block for +x."""
    y0, y1 = basis(dims, None)
    rebuilt = np.zeros((dims + 1, dims + 1))
    for normal, angle, moment in far_faces(dims):
        rebuilt += np.outer(lobe(dims, normal), np.concatenate([[y0 * angle], y1 * moment]))
    o = (0,) * (dims - 1) + (-1,)  # the source at c - x: light travelling along +x
    np.testing.assert_allclose(propagation_blocks(dims, "exact")[o], rebuilt, rtol=0, atol=1e-12)
    centre = propagation_blocks(dims)[o]
    changed = np.abs(propagation_blocks(dims, "exact")[o] - centre) > 1e-6
    assert changed.sum() == dims + 1  # c0a, caa and ctt on each other axis: ca0, c00 stay


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_exact_float32_weights_are_designs_hex_values(dims):
    expected = {
        3: dict(c00="0x1.555556p-3", c0a="0x1.eb67a6p-3", ca0="0x1.2d9a6ap-5", caa="0x1.f91bdep-5", ctt="0x1.1e04a2p-4"),
        2: dict(c00="0x1p-2", c0a="0x1.45f306p-2", ca0="0x1.d1f1d0p-4", caa="0x1.43d136p-3", ctt="0x1.eebfacp-4"),
    }[dims]
    config = LpvConfig(dims, 1, faces="exact")
    for name, value in expected.items():
        assert float(config.weight(name)) == float.fromhex(value), name
    assert constants(dims) == constants(dims, "centre") and LpvConfig(dims, 1).faces == "centre"


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_exact_step_never_amplifies(dims):
    """The exact weights' Fourier symbol on the open lattice: spectral radius 1 at zero
    frequency and the checkerboard only (as the centre's), so the steady state exists
    where the flow's check says it does."""
    blocks = propagation_blocks(dims, "exact")
    ks = np.linspace(-math.pi, math.pi, 13 if dims == 3 else 49)
    worst = 0.0
    for k in itertools.product(ks, repeat=dims):
        radius = max(abs(np.linalg.eigvals(sum(b * np.exp(1j * np.dot(k, o)) for o, b in blocks.items()))))
        worst = max(worst, radius)
        if any(0.1 < abs(x) < math.pi - 0.1 for x in k):
            assert radius < 1 - 1e-3, k
    assert worst == pytest.approx(1.0, abs=1e-12)


def test_bad_faces_refused_in_one_line():
    with pytest.raises(FlowlightError, match=r"^faces: 'corner' is not one of centre, exact") as info:
        LpvConfig(3, 1, faces="corner")
    assert "\n" not in str(info.value)
    with pytest.raises(FlowlightError, match="faces"):
        constants(2, "middle")


def test_the_option_reaches_the_numpy_engine_and_the_exact_operator():
    """One float64 step of the numpy engine with exact faces is the exact operator's
    (lpv_matrix with the same config), and differs from the centre's."""
    rng = np.random.default_rng(3)
    scene = Scene(transmittance=np.full((5, 6), 0.9, np.float32), emission=rng.uniform(0, 1, (5, 6, 1)).astype(np.float32))
    config = LpvConfig(2, 1, precision="float64", faces="exact")
    backend = get_lpv_backend("numpy")(scene, config)
    start = rng.uniform(-1, 1, (5, 6, 1, 3))
    backend.write_coefficients(start)
    backend.step(1)
    matrix, b = lpv_matrix(scene, config)
    j = np.zeros((3, 5, 6))
    j[0] = config.weight("K0") * scene.dense_emission()[..., 0]
    expected = matrix @ np.moveaxis(start[..., 0, :], -1, 0).ravel() + b[0] + j.ravel()
    got = np.moveaxis(backend.read_coefficients()[..., 0, :], -1, 0).ravel()
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-13)
    centre, _ = lpv_matrix(scene, LpvConfig(2, 1, precision="float64"))
    assert abs(centre - matrix).max() > 0.01


@pytest.mark.parametrize("dims,n", [(2, 9), (3, 7)], ids=["2d", "3d"])
def test_beam_first_step_measured_is_the_weights(dims, n):
    """flowlight/study/lpv_faces.py's beam, one step in open space: power kept, and the
    share ahead is ``c00 + c0a Y1 / Y0`` (its v0 sent on along the beam), per option."""
    from flowlight.study.lpv_faces import beam, wall_first_step

    for faces in ("centre", "exact"):
        c = constants(dims, faces)
        first = beam(dims, faces, n, steps=1)["step 1"]
        assert first["kept"] == pytest.approx(1.0, abs=1e-13)
        assert first["ahead"] == pytest.approx(c["c00"] + c["c0a"] * c["Y1"] / c["Y0"], abs=1e-13)
        assert first["spread"] == pytest.approx(math.sqrt(2 * (dims - 1) * c["c00"]), abs=1e-13)
    assert round(wall_first_step(dims, "centre")["room"], 3) == {2: 1.118, 3: 1.138}[dims]  # docs/lpv.md's table
    assert round(wall_first_step(dims, "exact")["room"], 3) == {2: 1.104, 3: 1.110}[dims]


def test_design_states_the_hex_values_naive_lpv_uses():
    """DESIGN.md "Exact face integrals" is the contract: its float32 hex values are those
    tests/naive_lpv.py (which wrote the vectors) and flowlight round to."""
    import re
    from pathlib import Path

    import naive_lpv

    text = (Path(__file__).resolve().parents[1] / "docs" / "DESIGN.md").read_text()
    section = text.split("### Exact face integrals (added by the project)")[1].split("\n### ")[0]
    section = " ".join(section.split())
    for dims in (3, 2):
        found = re.search(rf"{dims}D c0a `(\S+)`, caa `(\S+)`, ctt `(\S+)`", section)
        assert found, f"DESIGN.md: no {dims}D hex values"
        stated = dict(zip(("c0a", "caa", "ctt"), found.groups()))
        assert stated == naive_lpv.HEX_EXACT[dims]
        config = LpvConfig(dims, 1, faces="exact")
        assert all(float(config.weight(n)) == float.fromhex(v) for n, v in stated.items())


def test_a_simulation_takes_the_face_rule_from_its_model():
    """``Simulation(model=LpvModel(faces="exact"))`` runs the exact weights, its steady
    state is the exact operator's, the host frame's further bounce takes them, and a
    bad rule is refused in one line."""
    from flowlight import LpvModel, Scene, Simulation
    from flowlight.light.lpv_frame import feedback
    from flowlight.light.traversal import exposed_faces

    t = np.ones((6, 7))
    t[:, 0] = 0.0
    e = np.zeros((6, 7, 1))
    e[3, 4] = 1.0
    scene = Scene(transmittance=t, emission=e, albedo=np.full((6, 7, 1), 0.5))
    exact = Simulation(scene, model=LpvModel(faces="exact"))
    assert exact.config.faces == "exact" and Simulation(scene, model="lpv").config.faces == "centre"
    assert repr(LpvModel(faces="exact")) == "LpvModel(faces='exact')"
    exact.run(200)
    centre = Simulation(scene, model="lpv")
    centre.run(200)
    assert not np.array_equal(exact.light, centre.light)
    faces = exposed_faces(scene.transmittance)
    ours = feedback(scene, faces, exact.coefficients, "exact")
    assert not np.allclose(ours, feedback(scene, faces, exact.coefficients, "centre"))
    with pytest.raises(FlowlightError, match="faces"):
        LpvModel(faces="corner")
