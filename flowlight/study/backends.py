"""The backends section: the time per iteration of every backend flowlight knows, on the
same room (they compute the same bits). A backend that cannot run here is not timed; the
figures, the table and the log say why.
"""

from __future__ import annotations

from flowlight.backends import backend_names
from flowlight.io.builtins import room
from flowlight.study.formatting import md_table, num
from flowlight.study.scenes import Profile
from flowlight.study.timing import time_where_available


def measure_backends(profile: Profile, log=print) -> dict:
    """Backend name -> ``seconds`` per iteration on the room of edge ``profile.timing``,
    or ``error``: why it cannot run here (also sent to ``log``)."""
    n = profile.timing
    scene = room(n, n, channels=1)
    data = {}
    for name in backend_names():
        seconds, why = time_where_available(scene, name, **profile.timed)
        if why is not None:
            data[name] = dict(error=why)
            log(f"study: backends: {name} not timed: {why}")
        else:
            data[name] = dict(seconds=seconds)
    return data


def fastest_backend(data: dict) -> str:
    """The backend with the lowest time per iteration in :func:`measure_backends`'s figures."""
    timed = {k: v["seconds"] for k, v in data.items() if "seconds" in v}
    return min(timed, key=timed.get) if timed else "numpy"


def markdown_backends(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_backends`'s figures."""
    n = profile.timing
    cells = n * n
    rows, unavailable = [], []
    for name, case in data.items():
        if "error" in case:
            rows.append([name, "unavailable: " + case["error"][:80], "-"])
            unavailable.append(f"{name} ({case['error']})")
        else:
            rows.append([name, num(case["seconds"] * 1e3), num(cells / case["seconds"] / 1e6)])
    return "\n".join(
        [
            "## Backends",
            "",
            f"Room {n}^2, 1 channel, kernel 4, float32; all backends compute the same bits "
            "(the cross-backend tests hold them to it).",
            "",
            md_table(["backend", "ms / iteration", "M cells / s"], rows),
            "",
        ]
        + (["Not timed here: " + "; ".join(unavailable) + ".", ""] if unavailable else [])
    )
