"""Every lesson runs top to bottom through a real Jupyter kernel (quick setting); each
ends with assertions of what it teaches, then exercises whose answers (lessons/answers/,
for the teacher) run too.

The executed notebook is what a class sees (in JupyterLab, as the HTML copy of
``make lessons-html`` or as a page of the site of ``make docs``), so it is checked as a
student would read it: no warnings, at least three figures, each of which shows in the
HTML, no stray reprs, no dead widgets. Each lesson is executed once a session
(tests/conftest.py's ``executed``, which tests/test_docs_site.py builds its site from).

A lesson also runs as a plain script (``python lessons/NN_title.py``). The lesson's code
is the same there; what differs is :mod:`flowlight.apps.teach` outside a notebook (each
figure written and announced, a slider as its frames), which the default suite checks
for every figure kind and on one lesson run as a script; ``FLOWLIGHT_SLOW=1`` runs every
lesson as a script."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import jupytext
import pytest

from flowlight.apps import lessons as runner
from flowlight.apps.lessons import SharedKernel, claims_held, execute, lesson_files
from conftest import SLOW
from helpers import python_script

ROOT = Path(__file__).resolve().parents[1]
LESSONS = lesson_files(ROOT / "lessons")
IDS = [p.stem for p in LESSONS]
ANSWERS = ROOT / "lessons" / "answers"

# What a cell shows when its last expression returns a value nobody meant to show
STRAY_REPR = re.compile(r"PosixPath\(|WindowsPath\(|<function |<[\w.]+ object at 0x|<IPython\.core\.display\.\w+ object>|&lt;IPython\.core\.display")
IMAGE_TYPES = ("image/png", "image/jpeg", "image/gif", "image/svg+xml")
# MIME types the HTML copy renders as something other than text (nbconvert's HTML priority)
HTML_VISIBLE = ("text/html", "image/svg+xml", "image/png", "image/jpeg")
HTML_IMAGE = re.compile(r'<img\b[^>]*\bsrc="data:image/')


def outputs(notebook, kind=None):
    """(cell index, output) of every code cell's outputs, of one output_type if given."""
    for index, cell in enumerate(notebook.cells):
        if cell.cell_type == "code":
            for output in cell.get("outputs", []):
                if kind is None or output.output_type == kind:
                    yield index, output


def is_figure(output) -> bool:
    data = output.get("data", {})
    return any(t in data for t in IMAGE_TYPES) or "<img" in data.get("text/html", "")


def test_there_are_lessons():
    assert len(LESSONS) >= 5


@pytest.mark.parametrize("path", LESSONS, ids=IDS)
def test_lesson_runs_in_a_jupyter_kernel(path, executed):
    run = executed(path)
    text = "".join(o.get("text", "") for _, o in outputs(run.notebook, "stream"))
    assert "all claims hold" in text
    assert any(p.suffix in (".png", ".gif") for p in run.out.iterdir())  # it wrote its figures


@pytest.mark.parametrize("path", LESSONS, ids=IDS)
def test_the_claims_that_held_are_the_assertions_that_ran(path, executed):
    """Every assertion on the way to "all claims hold" (none of the lessons asserts
    inside a function), each as one line."""
    notebook = executed(path).notebook
    last = next(i for i, c in enumerate(notebook.cells) if c.cell_type == "code" and "all claims hold" in c.source)
    asserts = sum(len(re.findall(r"^\s*assert\b", c.source, re.MULTILINE)) for c in notebook.cells[: last + 1] if c.cell_type == "code")
    claims = claims_held(notebook)
    assert len(claims) == asserts > 0, claims
    assert all(claim and "\n" not in claim for claim in claims)


def test_the_runner_finds_the_lessons_from_anywhere_and_prints_the_claims(executed, tmp_path, monkeypatch, capsys):
    """From another working folder, ``python -m flowlight.apps.lessons 02`` runs the
    repository's lesson 02 (its execution is the shared one) and lists its claims."""
    ran = []
    monkeypatch.setattr(runner, "execute", lambda path, quick=False: ran.append(path) or executed(path).notebook)
    monkeypatch.chdir(tmp_path)
    assert runner.main(["02"]) == 0
    assert ran == [LESSONS[1]] and LESSONS[1].name.startswith("02_")
    printed = capsys.readouterr().out.splitlines()
    claims = claims_held(executed(LESSONS[1]).notebook)
    assert printed[0].startswith(f"{LESSONS[1].name}: ran in ") and printed[0].endswith(f"; {len(claims)} claims held:")
    assert printed[1:] == [f"  - {claim}" for claim in claims]


def test_the_runner_refuses_in_one_line_naming_where_it_looked(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(runner, "REPOSITORY_LESSONS", tmp_path / "gone")
    assert runner.main([]) == 2
    said = capsys.readouterr().err
    assert said.count("\n") == 1 and f"no lessons folder at {tmp_path / 'gone'}" in said, said


@pytest.mark.parametrize("path", LESSONS, ids=IDS)
def test_lesson_has_no_warnings(path, executed):
    """Nothing on stderr: neither in a cell's output nor from the kernel process."""
    run = executed(path)
    in_cells = [(i, o.text) for i, o in outputs(run.notebook, "stream") if o.name == "stderr"]
    assert not in_cells, f"cells wrote to stderr: {in_cells}"
    assert not run.kernel_stderr.strip(), f"the kernel wrote to stderr:\n{run.kernel_stderr[-2000:]}"


@pytest.mark.parametrize("path", LESSONS, ids=IDS)
def test_lesson_shows_at_least_three_figures(path, executed):
    run = executed(path)
    figures = [i for i, o in outputs(run.notebook) if is_figure(o)]
    assert len(figures) >= 3, f"{len(figures)} figures (in cells {figures})"
    assert len(HTML_IMAGE.findall(run.html)) >= 3, "the HTML copy shows fewer than three figures"


@pytest.mark.parametrize("path", LESSONS, ids=IDS)
def test_every_figure_shows_in_the_html_copy(path, executed):
    """Each displayed output has a form the HTML copy renders (an animated GIF as an
    <img> in text/html: nbconvert has no image/gif), and no live widget is left in the
    executed copy: a slider there has become its precomputed frames."""
    run = executed(path)
    for index, output in outputs(run.notebook, "display_data"):
        data = output.get("data", {})
        assert "application/vnd.jupyter.widget-view+json" not in data, f"cell {index}: a live widget in the executed copy"
        assert any(t in data for t in HTML_VISIBLE), f"cell {index}: {sorted(data)} shows only as text in the HTML copy"


@pytest.mark.parametrize("path", LESSONS, ids=IDS)
def test_lesson_shows_no_stray_reprs(path, executed):
    run = executed(path)
    for index, output in outputs(run.notebook, "execute_result"):
        text = output.get("data", {}).get("text/plain", "")
        assert not STRAY_REPR.search(text), f"cell {index} shows {text!r}"
    found = STRAY_REPR.search(run.html)
    assert not found, f"the HTML copy shows {run.html[found.start() - 80 : found.end() + 80]!r}"


def exercise_numbers(text: str, pattern: str) -> list[int]:
    return [int(n) for n in re.findall(pattern, text)]


def last_markdown(path: Path):
    notebook = jupytext.read(path)
    markdown = [i for i, c in enumerate(notebook.cells) if c.cell_type == "markdown"]
    return notebook, markdown[-1]


@pytest.mark.parametrize("path", LESSONS, ids=IDS)
def test_lesson_ends_with_exercises(path):
    """The last Markdown cell is '## Exercises' with one or two numbered exercises,
    after the checked claims; only empty or comment-only code cells follow it (room
    for the students' answers)."""
    notebook, last = last_markdown(path)
    source = notebook.cells[last].source
    assert source.lstrip().startswith("## Exercises"), f"the last Markdown cell starts {source[:40]!r}"
    numbers = exercise_numbers(source, r"\*\*Exercise (\d+)\.\*\*")
    assert numbers in ([1], [1, 2]), f"exercises numbered {numbers}"
    claims = [i for i, c in enumerate(notebook.cells) if "all claims hold" in c.source]
    assert claims and claims[-1] < last, "the exercises come after the checked claims"
    for cell in notebook.cells[last + 1 :]:
        code = [line for line in cell.source.splitlines() if line.strip() and not line.lstrip().startswith("#")]
        assert not code, f"code after the exercises: {cell.source[:80]!r}"


@pytest.mark.parametrize("path", LESSONS, ids=IDS)
def test_answers_run(path, tmp_path):
    """lessons/answers/NN_title.py answers each exercise in a '# %% Exercise N' cell,
    checks its answer with assertions, and runs as a plain script (quick)."""
    answers = ANSWERS / path.name
    assert answers.is_file(), f"no answers file {answers.relative_to(ROOT)}"
    notebook, last = last_markdown(path)
    asked = exercise_numbers(notebook.cells[last].source, r"\*\*Exercise (\d+)\.\*\*")
    answered = exercise_numbers(answers.read_text(encoding="utf-8"), r"(?m)^# %% Exercise (\d+)")
    assert answered == asked, f"lesson asks exercises {asked}, the answers file answers {answered}"
    # forked from one process that has imported flowlight and altair (tests/helpers.py)
    env = {"FLOWLIGHT_LESSON_QUICK": "1", "FLOWLIGHT_LESSON_OUT": str(tmp_path)}
    done = python_script(answers, env=env, cwd=ROOT, timeout=300, preload=("altair",))
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"answers {path.name[:2]}: all hold" in done.stdout


SCRIPT_IN_DEFAULT = "02_iterative_flow"
"""The lesson that also runs as a plain script in the default suite (the quickest)."""


@pytest.mark.parametrize("path", [pytest.param(p, id=p.stem, marks=() if p.stem == SCRIPT_IN_DEFAULT else pytest.mark.slow) for p in LESSONS])
def test_lesson_runs_as_a_plain_script(path, tmp_path):
    # forked as the answers are (tests/helpers.py's python_script: python SCRIPT as run from a fresh interpreter)
    env = {"FLOWLIGHT_LESSON_QUICK": "1", "FLOWLIGHT_LESSON_OUT": str(tmp_path)}
    done = python_script(path, env=env, cwd=path.parent.parent, timeout=300, preload=("altair",))
    assert done.returncode == 0, done.stderr[-2000:]
    assert "all claims hold" in done.stdout


def test_outside_a_notebook_every_figure_is_written_and_announced(tmp_path, monkeypatch, capsys):
    """What a plain script of a lesson does differently from the kernel: each teach
    figure is a file, and the script says where it went; nothing is displayed."""
    import altair as alt
    import numpy as np

    from flowlight.apps import teach

    monkeypatch.setenv("FLOWLIGHT_LESSON_OUT", str(tmp_path))
    monkeypatch.delenv("FLOWLIGHT_LESSON_STATIC", raising=False)
    monkeypatch.setattr("IPython.display.display", lambda *a, **k: pytest.fail("displayed outside a notebook"))
    assert not teach.in_notebook() and not teach.live()
    picture = np.zeros((4, 6, 3), np.uint8)
    light = np.ones((4, 6, 1), np.float32)
    chart = alt.Chart(alt.Data(values=[{"x": 1, "y": 2}])).mark_point().encode(x="x:Q", y="y:Q")
    assert teach.show("t_light", light) is None and teach.show("t_picture", picture) is None
    assert teach.animate("t_frames", [picture, picture + 9], caption="two frames") is None
    assert teach.chart("t_chart", chart) is None
    assert teach.panels("t_panels", {"a": picture, "b": picture}) is None
    assert teach.slider("t_slider", lambda iterations=1: picture + iterations, frames=3, iterations=(0, 10)) is None
    printed = capsys.readouterr().out.splitlines()
    assert printed == [
        f"[figure] {tmp_path / 't_light.png'}", f"[figure] {tmp_path / 't_picture.png'}",
        f"[animation] {tmp_path / 't_frames.gif'} (2 frames): two frames", f"[chart] {tmp_path / 't_chart.png'}",
        f"[chart] {tmp_path / 't_panels.png'}",
        f"[animation] {tmp_path / 't_slider.gif'} (3 frames): iterations = 0, 5, 10 (one frame each; in JupyterLab, a slider)",
    ], printed
    for name in ("t_light.png", "t_picture.png", "t_frames.gif", "t_chart.png", "t_panels.png", "t_slider.gif"):
        assert (tmp_path / name).stat().st_size > 0, name


def test_a_slider_is_live_in_a_notebook_and_frames_elsewhere(tmp_path, monkeypatch):
    """In JupyterLab the slider is an ipywidgets one; in the executed copy (the lesson
    runner sets FLOWLIGHT_LESSON_STATIC=1) and in a plain script it is its precomputed
    frames, an animated GIF."""
    import numpy as np

    from flowlight.apps import teach

    monkeypatch.setenv("FLOWLIGHT_LESSON_OUT", str(tmp_path))
    calls = []

    def frame(iterations=5):
        calls.append(iterations)
        return np.full((4, 6, 3), iterations, np.uint8)

    shown = []
    monkeypatch.setattr(teach, "in_notebook", lambda: True)
    monkeypatch.setattr("IPython.display.display", lambda *objects, **kw: shown.extend(objects))
    monkeypatch.delenv("FLOWLIGHT_LESSON_STATIC", raising=False)
    import ipywidgets

    assert teach.slider("t_slider", frame, iterations=(0, 100, 5)) is None
    assert isinstance(shown[-1], ipywidgets.interactive) and not (tmp_path / "t_slider.gif").exists()
    assert shown[-1].children[0].value == 5 and calls == [5]  # drawn once (into the widget's output), at the function's default
    monkeypatch.setenv("FLOWLIGHT_LESSON_STATIC", "1")
    calls.clear()
    shown.clear()
    assert teach.slider("t_slider", frame, frames=5, iterations=(0, 100, 5)) is None
    assert calls == [0, 25, 50, 75, 100] and (tmp_path / "t_slider.gif").exists()
    assert "iterations = 0, 25, 50, 75, 100" in shown[0]["text/html"]  # the caption under the animation


@pytest.mark.slow  # the default suite proves it whole: test_classroom_start asks make lessons' server for a lesson as a notebook
def test_jupyterlab_opens_the_lessons_as_notebooks():
    """make lessons opens lessons/*.py in JupyterLab: jupytext's server extension is on."""
    done = subprocess.run([str(Path(sys.executable).with_name("jupyter")), "server", "extension", "list"], capture_output=True, text=True)
    assert "jupytext" in (done.stdout + done.stderr) and "enabled" in (done.stdout + done.stderr)


def test_the_shared_kernel_keeps_no_name_and_no_warning_from_a_lesson_before(tmp_path):
    """The shared kernel (the default suite's) runs a lesson as a fresh one would: a
    name defined by an earlier lesson is gone, and a warning an earlier lesson gave is
    shown again."""
    first, second = tmp_path / "01_first.py", tmp_path / "02_second.py"
    (tmp_path / "warner.py").write_text('import warnings\n\ndef warn():\n    warnings.warn("the same warning", UserWarning)\n')
    warn = f"import sys\nsys.path.insert(0, {str(tmp_path)!r})\nimport warner\nwarner.warn()\n"  # a module's warning, as a library's
    first.write_text(f"# %%\nimport numpy as np\nbefore = 1\n\n# %%\n{warn}")
    second.write_text(f"# %%\n{warn}\n# %%\nprint(sorted({{'np', 'before'}} & set(dir())))\n")
    kernel = SharedKernel()
    try:
        ran = [execute(path, kernel=kernel, timeout=120) for path in (first, second)]
    finally:
        kernel.close()
    assert "the same warning" in str(ran[0].cells[1].outputs)
    assert "the same warning" in str(ran[1].cells[0].outputs), ran[1].cells[0].outputs
    assert "[]" in str(ran[1].cells[1].outputs), ran[1].cells[1].outputs
