"""The LPV's propagation weights (docs/lpv.md) checked by integrating over the faces.

The solid angles are integrated numerically over each face of the destination cell; the
five weights per dimension are rebuilt from the paper's face-by-face rule (flux onto each
face, re-emitted as a clamped-cosine lobe) with plain vectors, and compared with the
closed forms that flowlight uses and with DESIGN.md's float32 values.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import integrate

from flowlight.model.lpv import LpvConfig, constants, propagation_blocks

# Kaplanyan and Dachsbacher 2010's values as public implementations quote them (the paper
# divides by 4 pi; the numerators are the solid angles in steradians).
PAPER_FRONT = 0.4006696846
PAPER_SIDE = 0.4234413544


def face_solid_angle_3d(front: bool) -> float:
    """Solid angle of a face of the cell one step along +x, seen from the origin, by
    numerical integration of cos(theta) / r^2 over the face."""
    if front:  # the plane x = 3/2, |y|, |z| <= 1/2
        f = lambda z, y: 1.5 / (1.5**2 + y * y + z * z) ** 1.5
        value, _ = integrate.dblquad(f, -0.5, 0.5, -0.5, 0.5, epsabs=1e-13, epsrel=1e-13)
    else:  # the plane y = 1/2, 1/2 <= x <= 3/2, |z| <= 1/2
        f = lambda z, x: 0.5 / (x * x + 0.25 + z * z) ** 1.5
        value, _ = integrate.dblquad(f, 0.5, 1.5, -0.5, 0.5, epsabs=1e-13, epsrel=1e-13)
    return value


def face_angle_2d(front: bool) -> float:
    """Plane angle of an edge of the cell one step along +x, seen from the origin."""
    if front:
        f = lambda y: 1.5 / (1.5**2 + y * y)
        value, _ = integrate.quad(f, -0.5, 0.5, epsabs=1e-14)
    else:
        f = lambda x: 0.5 / (x * x + 0.25)
        value, _ = integrate.quad(f, 0.5, 1.5, epsabs=1e-14)
    return value


def test_3d_solid_angles_integrated_over_the_faces():
    c = constants(3)
    front, side = face_solid_angle_3d(True), face_solid_angle_3d(False)
    assert front == pytest.approx(c["wF"], abs=1e-11)
    assert side == pytest.approx(c["wS"], abs=1e-11)
    # the five far faces see what the near face sees: 2 pi / 3; six directions, 4 pi
    assert front + 4 * side == pytest.approx(2 * math.pi / 3, abs=1e-11)
    assert 6 * (front + 4 * side) == pytest.approx(4 * math.pi, abs=1e-10)


def test_2d_angles_integrated_over_the_edges():
    c = constants(2)
    assert face_angle_2d(True) == pytest.approx(c["wF"], abs=1e-13)
    assert face_angle_2d(False) == pytest.approx(c["wS"], abs=1e-13)
    assert 4 * (c["wF"] + 2 * c["wS"]) == pytest.approx(2 * math.pi, abs=1e-13)


def test_against_the_papers_values():
    """The front face agrees with the paper to all its ten digits; the side face differs
    by 1e-5 sr in the fifth decimal (docs/lpv.md: a digit slip in the quoted value)."""
    c = constants(3)
    assert abs(c["wF"] - PAPER_FRONT) < 1e-10
    assert abs(c["wS"] - 0.4234313544) < 1e-10
    assert abs(c["wS"] - PAPER_SIDE) == pytest.approx(1e-5, abs=1e-10)
    # with the quoted side value the five faces would see more than the near face does
    assert PAPER_FRONT + 4 * PAPER_SIDE - 2 * math.pi / 3 == pytest.approx(4e-5, abs=1e-9)


def basis(dims: int, w: np.ndarray) -> np.ndarray:
    if dims == 3:
        return np.concatenate([[1 / (2 * math.sqrt(math.pi))], math.sqrt(3) / (2 * math.sqrt(math.pi)) * w])
    return np.concatenate([[1 / math.sqrt(2 * math.pi)], w / math.sqrt(math.pi)])


def lobe_per_unit_flux(dims: int, n: np.ndarray) -> np.ndarray:
    """A clamped-cosine lobe about n carrying unit flux, projected on the basis by
    numerical integration over directions."""
    if dims == 2:
        f = lambda phi, i: max(0.0, n @ [math.cos(phi), math.sin(phi)]) * basis(2, np.array([math.cos(phi), math.sin(phi)]))[i]
        proj = np.array([integrate.quad(f, -math.pi, math.pi, args=(i,), limit=200, points=[-math.pi / 2, 0, math.pi / 2])[0] for i in range(3)])
        return proj / 2.0  # the lobe integrates to 2 over the circle
    # 3D: closed form of the projection (sqrt(pi)/2, sqrt(pi/3) n), checked in the next test
    return np.concatenate([[math.sqrt(math.pi) / 2], math.sqrt(math.pi / 3) * n]) / math.pi


def test_3d_cosine_lobe_projection():
    n = np.array([0.0, 0.0, 1.0])
    for i, expected in enumerate(np.concatenate([[math.sqrt(math.pi) / 2], math.sqrt(math.pi / 3) * n])):
        f = lambda th, ph: max(0.0, math.cos(th)) * basis(3, np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)]))[i] * math.sin(th)
        value, _ = integrate.dblquad(f, 0, 2 * math.pi, 0, math.pi / 2, epsabs=1e-11)
        assert value == pytest.approx(expected, abs=1e-9)


def paper_matrix(dims: int, axis: int, sign: int) -> np.ndarray:
    """The step's matrix rebuilt face by face from the paper's rule, light moving along
    world axis ``axis`` with ``sign``: flux dOmega_f * I(w_f) onto each of the five far
    faces (angles integrated numerically), re-emitted as a unit-flux lobe about n_f."""
    e = np.zeros(dims)
    e[axis] = sign
    faces = [(e, e, face_solid_angle_3d(True) if dims == 3 else face_angle_2d(True))]
    side = face_solid_angle_3d(False) if dims == 3 else face_angle_2d(False)
    for t_axis, t_sign in itertools.product(range(dims), (-1, 1)):
        if t_axis == axis:
            continue
        t = np.zeros(dims)
        t[t_axis] = t_sign
        w = (e + 0.5 * t) / np.linalg.norm(e + 0.5 * t)
        faces.append((w, t, side))
    m = np.zeros((dims + 1, dims + 1))
    for w, normal, angle in faces:
        m += angle * np.outer(lobe_per_unit_flux(dims, normal), basis(dims, w))
    return m


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_weights_rebuilt_face_by_face(dims):
    blocks = propagation_blocks(dims)
    for o, block in blocks.items():
        k = next(i for i, step in enumerate(o) if step)
        rebuilt = paper_matrix(dims, dims - 1 - k, -o[k])
        np.testing.assert_allclose(block, rebuilt, rtol=0, atol=1e-9, err_msg=f"offset {o}")


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_float32_weights_are_designs_hex_values(dims):
    """DESIGN.md states the float32 weights in hex; flowlight's rounding gives them."""
    expected = {
        3: dict(c00="0x1.555556p-3", c0a="0x1.0e5daap-2", ca0="0x1.2d9a6ap-5", caa="0x1.05322ep-4",
                ctt="0x1.edc904p-5", Y0="0x1.20dd76p-2", K0="0x1.c5bf8ap+1", K1="0x1.05f8bep+2"),
        2: dict(c00="0x1p-2", c0a="0x1.5379aap-2", ca0="0x1.d1f1d0p-4", caa="0x1.4978fap-3",
                ctt="0x1.a8a6dcp-4", Y0="0x1.988454p-2", K0="0x1.40d932p+1", K1="0x1.645f7cp+1"),
    }[dims]
    config = LpvConfig(dims, 1)
    for name, value in expected.items():
        assert float(config.weight(name)) == float.fromhex(value), name


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_symbol_spectral_radius_is_one_at_zero_frequency_only(dims):
    """On the infinite open lattice one step's Fourier symbol never amplifies; its
    spectral radius is 1 only at zero frequency (the isotropic coefficient: light is
    passed on, not made) and at the checkerboard frequency (eigenvalue -1, the odd/even
    decoupling the flow's plain average has too)."""
    blocks = propagation_blocks(dims)
    worst = 0.0
    ks = np.linspace(-math.pi, math.pi, 17 if dims == 3 else 65)
    for k in itertools.product(ks, repeat=dims):
        symbol = sum(block * np.exp(1j * np.dot(k, o)) for o, block in blocks.items())
        radius = max(abs(np.linalg.eigvals(symbol)))
        worst = max(worst, radius)
        if any(0.1 < abs(x) < math.pi - 0.1 for x in k) or (any(abs(x) > 0.1 for x in k) and any(abs(x) < 0.1 for x in k)):
            assert radius < 1 - 1e-3, k
    checkerboard = sum(block * np.exp(1j * math.pi * sum(o)) for o, block in blocks.items())
    assert min(np.linalg.eigvals(checkerboard).real) == pytest.approx(-1.0, abs=1e-12)
    assert worst == pytest.approx(1.0, abs=1e-12)
    zero = sum(blocks.values())
    assert zero[0, 0] == pytest.approx(1.0, abs=1e-15)
