"""How the study report writes what it measured: Markdown tables, numbers to a few
significant figures, and Vega-Altair charts rendered to PNG (by vl-convert, Pillow-free).

Measures nothing; every section's Markdown goes through these helpers.
"""

from __future__ import annotations

import math
from pathlib import Path

from flowlight.io.files import atomic_path


def md_table(header, rows) -> str:
    """A Markdown table: one header row, then one row per item of ``rows`` (cells through ``str``)."""
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def num(x, digits: int = 3) -> str:
    """``x`` to ``digits`` significant figures; ``-`` for None (not measured), ``inf`` for a
    float that is not finite."""
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "inf"
    return f"{x:.{digits}g}"


def write_chart_png(chart, path: Path) -> None:
    """Render an Altair chart to ``path`` as PNG, atomically."""
    import vl_convert as vlc  # a large import, only needed where charts are drawn

    png = vlc.vegalite_to_png(chart.to_json(), scale=1.5)
    with atomic_path(path) as tmp:
        tmp.write_bytes(png)
