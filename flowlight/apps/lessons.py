"""Run the lessons through a real Jupyter kernel, and export executed HTML copies.

    python -m flowlight.apps.lessons [--quick] [--html DIR] [--dir lessons] [NAME ...]

Each ``lessons/NN_title.py`` (jupytext percent format) is read as a notebook, executed
top to bottom with nbclient on this environment's ipykernel (an error in any cell fails
the run: no ``allow_errors``), and with ``--html`` written as ``DIR/NN_title.html``
(nbconvert, images inline). ``--quick`` sets ``FLOWLIGHT_LESSON_QUICK=1`` (small grids).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path


def lesson_files(folder: Path, names=()) -> list[Path]:
    files = sorted(p for p in folder.glob("[0-9][0-9]_*.py"))
    if names:
        files = [p for p in files if any(p.stem.startswith(n) or p.name == n for n in names)]
    return files


def execute(path: Path, quick: bool = False, timeout: int = 600):
    """Execute one lesson in a fresh kernel; returns the executed notebook."""
    import jupytext
    from nbclient import NotebookClient

    notebook = jupytext.read(path)
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    env_before = os.environ.get("FLOWLIGHT_LESSON_QUICK")
    if quick:
        os.environ["FLOWLIGHT_LESSON_QUICK"] = "1"
    try:
        client = NotebookClient(notebook, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(path.parent.parent)}})
        client.execute()
    finally:
        if quick:
            if env_before is None:
                os.environ.pop("FLOWLIGHT_LESSON_QUICK", None)
            else:
                os.environ["FLOWLIGHT_LESSON_QUICK"] = env_before
    return notebook


def to_html(notebook, target: Path) -> None:
    from nbconvert import HTMLExporter

    from flowlight.io.files import atomic_path

    body, _ = HTMLExporter(embed_images=True).from_notebook_node(notebook)
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp:
        tmp.write_text(body, encoding="utf-8")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m flowlight.apps.lessons", description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="lessons to run (prefixes such as 01 or 03_convergence); default all")
    parser.add_argument("--dir", type=Path, default=Path("lessons"))
    parser.add_argument("--quick", action="store_true", help="small grids (FLOWLIGHT_LESSON_QUICK=1)")
    parser.add_argument("--html", type=Path, help="write executed HTML copies into this folder")
    args = parser.parse_args(argv)
    files = lesson_files(args.dir, args.names)
    if not files:
        print(f"flowlight lessons: error: no lessons matching {args.names or 'NN_*.py'} in {args.dir}", file=sys.stderr)
        return 2
    for path in files:
        start = time.perf_counter()
        notebook = execute(path, quick=args.quick)
        if args.html:
            to_html(notebook, args.html / f"{path.stem}.html")
        print(f"{path.name}: ran in {time.perf_counter() - start:.1f} s" + (f" -> {args.html / (path.stem + '.html')}" if args.html else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
