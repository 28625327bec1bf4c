"""Run the lessons through a real Jupyter kernel, and export executed HTML copies.

    python -m flowlight.apps.lessons [--quick] [--html DIR] [--dir FOLDER] [NAME ...]

The lessons are the repository's ``lessons/`` (found beside the package, from any
working folder; :func:`lessons_folder`) unless ``--dir`` names another folder. Each
``lessons/NN_title.py`` (jupytext percent format) is read as a notebook, executed
top to bottom with nbclient on this environment's ipykernel (an error in any cell fails
the run: no ``allow_errors``), and with ``--html`` written as ``DIR/NN_title.html``
(nbconvert, images inline). ``--quick`` sets ``FLOWLIGHT_LESSON_QUICK=1`` (small grids).
For each lesson it prints the claims that held (:func:`claims_held`: the assertions of
the cell that ends by printing "all claims hold").

The kernel is told ``FLOWLIGHT_LESSON_STATIC=1``: nobody is there to move a slider, so
:func:`flowlight.apps.teach.slider` shows its precomputed frames instead. The kernel
talks to this process over TCP on localhost, encrypted with CurveZMQ keys that the
kernel manager provisions (:func:`transport_options`).
"""

from __future__ import annotations

import argparse
import ast
import os
import sys
import time
from pathlib import Path

from flowlight.model.errors import FlowlightError


REPOSITORY_LESSONS = Path(__file__).resolve().parents[2] / "lessons"
"""The repository's lessons: ``lessons/`` beside the ``flowlight`` package's folder."""
ALL_HOLD = "all claims hold"
"""What a lesson's last checking cell prints once its assertions have passed."""


def lessons_folder(given: Path | None = None) -> Path:
    """The folder to run lessons from: ``given`` (``--dir``) or the repository's
    lessons; a FlowlightError naming where it looked when that is no folder."""
    folder = given if given is not None else REPOSITORY_LESSONS
    if not folder.is_dir():
        where = "" if given is not None else " (the repository's, beside the flowlight package; give --dir where the lessons are)"
        raise FlowlightError(f"no lessons folder at {folder.resolve()}{where}")
    return folder.resolve()


def claims_held(notebook) -> list[str]:
    """The claims an executed lesson checked: every assertion that ran on the way to the
    cell that printed "all claims hold", that cell's included (its message, or its
    condition where it has no string for one), in order; one inside a function is left
    out (it held only if called). A FlowlightError when no cell printed it (the claims
    did not all hold, or the lesson checks none)."""
    claims = []
    for cell in notebook.cells:
        if cell.cell_type != "code":
            continue
        claims += _assertions(cell.source)
        printed = "".join(o.get("text", "") for o in cell.get("outputs", []) if o.get("output_type") == "stream")
        if ALL_HOLD in printed:
            return claims
    raise FlowlightError(f'no cell printed "{ALL_HOLD}"')


def _assertions(source: str) -> list[str]:
    """The claims of one cell's assertions outside function and class bodies, in order
    (IPython's ``%`` and ``!`` lines read as blank)."""
    source = "\n".join("" if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines())
    found = []

    def visit(node):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
            return
        if isinstance(node, ast.Assert):
            said = node.msg.value if isinstance(node.msg, ast.Constant) and isinstance(node.msg.value, str) else None
            found.append(" ".join((said or ast.get_source_segment(source, node.test)).split()))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(source))
    return found


def lesson_files(folder: Path, names=()) -> list[Path]:
    files = sorted(p for p in folder.glob("[0-9][0-9]_*.py"))
    if names:
        files = [p for p in files if any(p.stem.startswith(n) or p.name == n for n in names)]
    return files


def transport_options() -> dict:
    """How the kernel manager should start the kernel: with CurveZMQ keys where it can.

    nbclient's kernel manager starts the kernel over TCP with ``transport_encryption``
    "disabled" (jupyter_client's default), so it hands the kernel no keys, and an
    ipykernel that supports encryption warns on its stderr that it runs "over TCP
    without encryption". ``auto`` makes the manager provision keys whenever the
    kernelspec declares CurveZMQ support (``metadata.supported_encryption``), which is
    exactly the kernels that warn. Older jupyter_client (no such setting) or a libzmq
    built without CurveZMQ: nothing is asked for."""
    import zmq
    from jupyter_client.manager import KernelManager

    if KernelManager.class_traits().get("transport_encryption") is not None and zmq.has("curve"):
        return {"transport_encryption": "auto"}
    return {}


def lesson_environment(quick: bool = False, env: dict | None = None) -> dict:
    """The variables a lesson's kernel is given: ``env``, ``FLOWLIGHT_LESSON_QUICK=1``
    when ``quick``, and ``FLOWLIGHT_LESSON_STATIC=1`` unless ``env`` says otherwise."""
    kernel_env = dict(env or {})
    if quick:
        kernel_env["FLOWLIGHT_LESSON_QUICK"] = "1"
    kernel_env.setdefault("FLOWLIGHT_LESSON_STATIC", "1")  # no one to move a slider: show its frames
    return kernel_env


def execute(path: Path, quick: bool = False, timeout: int = 600, env: dict | None = None, stderr=None, kernel=None):
    """Execute one lesson in a fresh kernel (or in ``kernel``, a :class:`SharedKernel`);
    returns the executed notebook.

    ``env``: variables added to the kernel's environment; ``stderr``: a file (with a
    ``fileno``) for the kernel process's own stderr (default: this process's; a shared
    kernel's was given when it started)."""
    import jupytext
    from nbclient import NotebookClient

    notebook = jupytext.read(path)
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    if kernel is not None:
        kernel.prepare(lesson_environment(quick, env), path.parent.parent, timeout)
        client = NotebookClient(notebook, km=kernel.manager, timeout=timeout)
        try:
            client.execute()
        finally:
            if client.kc is not None:
                client.kc.stop_channels()  # the kernel is the caller's: only this client ends
        return notebook
    kernel_env = dict(os.environ, **lesson_environment(quick, env))
    client = NotebookClient(notebook, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(path.parent.parent)}})
    client.execute(env=kernel_env, **transport_options(), **({"stderr": stderr} if stderr is not None else {}))
    return notebook


_PREPARE = """\
get_ipython().run_line_magic("reset", "-f")
import os as _os, sys as _sys, warnings as _warnings
_os.chdir({cwd!r})
_os.environ.update({env!r})
if not hasattr(_warnings, "_flowlight_filters"):
    _warnings._flowlight_filters = list(_warnings.filters)
_warnings.filters[:] = _warnings._flowlight_filters
_warnings.onceregistry.clear()
for _module in list(_sys.modules.values()):
    getattr(_module, "__warningregistry__", {{}}).clear()
del _os, _sys, _warnings, _module
"""


class SharedKernel:
    """One kernel that runs lessons in turn, as the tests do: the kernel's start and the
    imports (flowlight, altair) are paid once, not once a lesson. Before each lesson
    (:meth:`prepare`) the user's namespace is emptied (``%reset -f``: a lesson that
    lacks an import still fails), the warning filters and every module's record of the
    warnings already shown are put back (a lesson's warning shows in that lesson even
    if an earlier one gave it), and the lesson's folder and variables are set. What
    stays is what the process loaded and cached. A student's kernel is always fresh:
    :func:`execute` without ``kernel``, as ``python -m flowlight.apps.lessons`` runs."""

    def __init__(self, env: dict | None = None, stderr=None):
        from jupyter_client.manager import KernelManager

        self.manager = KernelManager(kernel_name="python3")
        self.manager.start_kernel(env=dict(os.environ, **(env or {})), **transport_options(),
                                  **({"stderr": stderr} if stderr is not None else {}))

    def prepare(self, env: dict, cwd: Path, timeout: int) -> None:
        """Empty the namespace and set ``cwd`` and ``env`` for the next lesson."""
        client = self.manager.client()
        client.start_channels()
        try:
            client.wait_for_ready(timeout=timeout)
            reply = client.execute_interactive(_PREPARE.format(cwd=str(cwd), env=env), silent=True, store_history=False,
                                               timeout=timeout)
        finally:
            client.stop_channels()
        if reply["content"]["status"] != "ok":
            raise FlowlightError(f"lessons: the shared kernel could not be reset: {reply['content'].get('evalue', '?')}")

    def close(self) -> None:
        """Stop the kernel."""
        self.manager.shutdown_kernel(now=True)


def to_html(notebook, target: Path) -> Path:
    """Write the executed notebook as one self-contained HTML file (images inline)."""
    from nbconvert import HTMLExporter

    from flowlight.io.files import atomic_path

    body, _ = HTMLExporter(embed_images=True).from_notebook_node(notebook)
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp:
        tmp.write_text(body, encoding="utf-8")
    return target


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m flowlight.apps.lessons", description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="lessons to run (prefixes such as 01 or 03_convergence); default all")
    parser.add_argument("--dir", type=Path, help="the folder of NN_title.py lessons (default: the repository's lessons/, from any working folder)")
    parser.add_argument("--quick", action="store_true", help="small grids (FLOWLIGHT_LESSON_QUICK=1)")
    parser.add_argument("--html", type=Path, help="write executed HTML copies into this folder")
    args = parser.parse_args(argv)
    try:
        folder = lessons_folder(args.dir)
        files = lesson_files(folder, args.names)
        if not files:
            raise FlowlightError(f"no lessons matching {args.names or 'NN_*.py'} in {folder}")
        for path in files:
            start = time.perf_counter()
            notebook = execute(path, quick=args.quick)
            claims = claims_held(notebook)
            if args.html:
                to_html(notebook, args.html / f"{path.stem}.html")
            print(f"{path.name}: ran in {time.perf_counter() - start:.1f} s" + (f" -> {args.html / (path.stem + '.html')}" if args.html else "") + f"; {len(claims)} claims held:")
            for claim in claims:
                print(f"  - {claim}")
    except FlowlightError as error:
        print(f"flowlight lessons: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
