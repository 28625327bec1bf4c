"""Build flowlight's documentation site: ``make docs``.

    python scripts/docs_site.py [--out build/site] [--notebooks DIR] [--quick]

The pages: the README as the front page (``index.html``), every ``docs/*.md`` as it
is (``docs/NAME.html``, so the README's links work unchanged), and every lesson in
``lessons/`` executed (``lessons/NN_title.html``, figures and slider frames
included). The lessons are executed here, each in a fresh Jupyter kernel as a
student's (:func:`flowlight.apps.lessons.execute`), and each must print "all claims
hold"; ``--notebooks DIR`` takes them already executed instead (``NN_title.ipynb``,
as the test suite does, which has run them once). The sources are laid out in
``OUT.src/`` (links to the README and ``docs/``, the notebooks written there) and
Sphinx builds them with the configuration in ``docs/site/`` (MyST-NB; warnings are
errors: a link to a page or file that is not there fails the build). Nothing is
fetched from the network.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "docs" / "site"
DEFAULT_OUT = ROOT / "build" / "site"


def lay_out(source: Path, notebooks: Path | None, quick: bool) -> list[Path]:
    """The Sphinx source folder: ``index.md`` (the README), ``docs`` (a link to the
    repository's) and ``lessons/*.ipynb``; returns the notebooks written."""
    import nbformat

    from flowlight.apps.lessons import claims_held, execute, lesson_files, lessons_folder
    from flowlight.model.errors import FlowlightError

    if source.exists():
        shutil.rmtree(source)
    (source / "lessons").mkdir(parents=True)
    (source / "index.md").symlink_to(ROOT / "README.md")
    (source / "docs").symlink_to(ROOT / "docs", target_is_directory=True)
    written = []
    for path in lesson_files(lessons_folder()):
        target = source / "lessons" / f"{path.stem}.ipynb"
        if notebooks is not None:
            given = notebooks / target.name
            if not given.is_file():
                raise SystemExit(f"docs_site: no executed notebook {given} for {path.name}")
            shutil.copyfile(given, target)
        else:
            start = time.perf_counter()
            notebook = execute(path, quick=quick)
            try:
                claims = claims_held(notebook)
            except FlowlightError as error:
                raise FlowlightError(f"{path.name}: {error}") from None
            nbformat.write(notebook, target)
            print(f"docs_site: {path.name} ran in {time.perf_counter() - start:.1f} s; {len(claims)} claims held", flush=True)
        written.append(target)
    return written


def build(out: Path, notebooks: Path | None = None, quick: bool = False) -> Path:
    """Lay out the sources and run Sphinx into ``out``; returns ``out/index.html``."""
    out = out.resolve()
    source = out.with_name(out.name + ".src")
    lay_out(source, notebooks, quick)
    if out.exists():
        shutil.rmtree(out)
    import sphinx.deprecation
    from sphinx.cmd.build import build_main

    arguments = ["-b", "html", "-q", "-W", "--keep-going", "-c", str(CONFIG), "-d", str(source / ".doctrees"), str(source), str(out)]
    with warnings.catch_warnings():  # the extensions' use of APIs Sphinx will remove: theirs to change, not a reader's
        for name in dir(sphinx.deprecation):
            if name.startswith("RemovedInSphinx"):
                warnings.simplefilter("ignore", getattr(sphinx.deprecation, name))
        status = build_main(arguments)  # in this process: what it has imported already (nbformat) is not paid again
    if status != 0:
        raise SystemExit(f"docs_site: Sphinx failed (exit status {status}): sphinx-build {' '.join(arguments)}")
    return out / "index.html"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python scripts/docs_site.py", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="the site's folder (default build/site)")
    parser.add_argument("--notebooks", type=Path, help="a folder of executed lessons (NN_title.ipynb) to use instead of running them")
    parser.add_argument("--quick", action="store_true", help="run the lessons with small grids (FLOWLIGHT_LESSON_QUICK=1)")
    args = parser.parse_args(argv)
    from flowlight.model.errors import FlowlightError

    try:
        index = build(args.out, args.notebooks, args.quick)
    except FlowlightError as error:  # a lesson whose claims did not all hold, or no lessons folder
        print(f"docs_site: error: {error}", file=sys.stderr)
        return 2
    print(f"docs_site: the site is in {index.parent}: open {index}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
