"""The centre-weight section: for each self weight, the iteration matrix's largest and
most negative eigenvalues (the smooth error's speed; the odd/even checkerboard mode's),
and the iterations the room needs to reach a true error of 1e-3.
"""

from __future__ import annotations

import scipy.sparse.linalg as spla

from flowlight.io.builtins import room
from flowlight.model.config import FlowConfig
from flowlight.model.steady import flow_matrix, steady_state
from flowlight.study.formatting import md_table, num
from flowlight.study.scenes import Profile
from flowlight.study.timing import iterations_to

SELF_WEIGHTS = (0.0, 0.1, 0.25, 0.5)


def measure_self_weight(profile: Profile) -> dict:
    """``str(self_weight)`` -> the ``largest`` and ``smallest`` (most negative) eigenvalue
    of the kernel-4 iteration matrix on the room of edge ``profile.sizes[1]``, and the
    ``iterations`` to a true error of 1e-3 (None where not reached)."""
    n = profile.sizes[1]
    scene = room(n, n, channels=1)
    data = {}
    for sw in SELF_WEIGHTS:
        cfg = FlowConfig(dims=2, channels=1, kernel=4, self_weight=sw)
        m, _ = flow_matrix(scene, cfg)
        top = spla.eigs(m, k=1, which="LR", return_eigenvectors=False, maxiter=20000, tol=1e-10)[0].real
        low = spla.eigs(m, k=1, which="SR", return_eigenvectors=False, maxiter=20000, tol=1e-10)[0].real
        found, _, _ = iterations_to(scene, steady_state(scene, cfg), (1e-3,), 8 * n * n, max(4, n // 4), self_weight=sw)
        its = found.get(1e-3, {}).get("iterations")
        data[str(sw)] = dict(largest=float(top), smallest=float(low), iterations=its)
    return data


def markdown_self_weight(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_self_weight`'s figures."""
    n = profile.sizes[1]
    rows = [[sw, num(case["largest"], 6), num(case["smallest"], 6), "-" if case["iterations"] is None else case["iterations"]] for sw, case in data.items()]
    return "\n".join(
        [
            "## The centre weight: odd/even decoupling and speed",
            "",
            f"Room {n}^2, kernel 4. The iteration matrix's largest eigenvalue sets the speed "
            "of the smooth error; its most negative one belongs to the odd/even "
            "(checkerboard) mode, which flips sign every step and decays as |lambda|^t. "
            "With sw = 0 the 4-cell average is bipartite and the two are equal in size: the "
            "checkerboard decays as slowly as the smoothest error. A centre weight pulls the "
            "negative end in, at the cost of slower smooth convergence.",
            "",
            md_table(["self_weight", "largest eigenvalue", "most negative eigenvalue", "iterations to 1e-3"], rows),
            "",
        ]
    )
