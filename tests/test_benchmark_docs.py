"""The benchmark docs are their JSON: every table in docs/benchmarks.md, docs/gl.md and
docs/opencl.md lies in a generated section, and rendering each section again from its
committed JSON, by the command its begin line names, leaves the doc unchanged.

A table edited by hand, a verdict typed next to it or a JSON committed without its doc
fails here. Nothing is measured: the commands run in their ``--from-json`` mode.
"""

from __future__ import annotations

import difflib
import importlib.util
import re
import shlex
import shutil
from pathlib import Path

import pytest

from flowlight import cli
from flowlight.apps import bench, benchdoc
from flowlight.io import markdown
from flowlight.model.errors import FlowlightError

ROOT = Path(__file__).resolve().parents[1]
DOCS = ("docs/benchmarks.md", "docs/gl.md", "docs/opencl.md")
# Docs whose generated sections are checked too, beside their reference tables (keys, options).
SECTION_DOCS = DOCS + ("docs/view.md",)

# Tables of these docs that are reference, not measurement: their header lines.
REFERENCE_TABLES = {"docs/opencl.md": ("| value | meaning |", "| define | when |")}

# The sections the docs must have: a doc that lost its markers is not "unchanged".
EXPECTED = {
    ("docs/benchmarks.md", "results-targets"),
    ("docs/benchmarks.md", "results"),
    ("docs/gl.md", "gl_variants"),
    ("docs/opencl.md", "local_size_sweep"),
    ("docs/benchmarks.md", "frame"),
    ("docs/view.md", "view_fps"),
}


def _script(name: str):
    """A benchmark script under benchmarks/, imported by path (it is not a package)."""
    spec = importlib.util.spec_from_file_location(f"benchmarks_{name}", ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _programs():
    """The program a begin line names -> its main(argv)."""
    gl_variants, local_size_sweep = _script("gl_variants"), _script("local_size_sweep")
    frame, view_fps = _script("frame"), _script("view_fps")
    return {
        frame.PROGRAM: frame.main,
        view_fps.PROGRAM: view_fps.main,
        bench.PROGRAM: lambda argv: cli.main(["bench", *argv]),
        gl_variants.PROGRAM: gl_variants.main,
        local_size_sweep.PROGRAM: local_size_sweep.main,
    }


def _outside_sections(text: str) -> str:
    """The text of a doc with its generated sections' bodies left out."""
    for section in markdown.sections(text):
        text = text.replace(section.body, "", 1)
    return text


GENERATED = [(doc, s) for doc in SECTION_DOCS for s in markdown.sections((ROOT / doc).read_text(encoding="utf-8"))]


def test_the_docs_have_their_sections():
    assert {(doc, s.name) for doc, s in GENERATED} >= EXPECTED


@pytest.mark.parametrize("doc", DOCS)
def test_every_table_is_generated(doc):
    """A Markdown table outside a generated section is a reference table or a mistake."""
    allowed = REFERENCE_TABLES.get(doc, ())
    stray, in_table = [], False
    for line in _outside_sections((ROOT / doc).read_text(encoding="utf-8")).splitlines():
        if line.startswith("|"):
            if not in_table and line.strip() not in allowed:
                stray.append(line)
            in_table = True
        else:
            in_table = False
    assert not stray, f"{doc}: tables outside a generated section (render them from a JSON): {stray}"


# A ratio typed in prose ("7.4x", "1.01-1.06x"): verdicts with figures belong in a section.
RATIO = re.compile(r"(?<![\w.])\d+(\.\d+)?x(?![\w.])")


@pytest.mark.parametrize("doc", DOCS)
def test_no_ratio_typed_outside_a_section(doc):
    text = _outside_sections((ROOT / doc).read_text(encoding="utf-8"))
    text = re.sub(r"`[^`]*`", "", text)  # code: options, describe() examples
    prose = [line for line in text.splitlines() if not line.startswith("    ")]  # not command lines
    found = [line for line in prose if RATIO.search(line)]
    assert not found, f"{doc}: ratios typed by hand (render them from the JSON): {found}"


def _command_of(doc: str, section: markdown.Section) -> tuple[str, list[str]]:
    """(the program, its words) of a begin line, checked to name this doc and JSON."""
    for program in _programs():
        if section.command.startswith(program + " "):
            words = shlex.split(section.command[len(program):])
            break
    else:
        raise AssertionError(f"{doc} section {section.name}: {section.command!r} is no known benchmark command")
    assert words[-4:] == ["--json", section.source, "--doc", doc], (
        f"{doc} section {section.name}: the command must write {section.source} and render into {doc}"
    )
    assert benchdoc.section_name(section.source) == section.name
    return program, words


@pytest.mark.parametrize("doc,section", GENERATED, ids=[f"{doc}-{s.name}" for doc, s in GENERATED])
def test_section_renders_from_its_committed_json(doc, section, tmp_path, monkeypatch, capsys):
    program, _ = _command_of(doc, section)
    for path in (doc, section.source):
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / path, tmp_path / path)
    monkeypatch.chdir(tmp_path)
    assert _programs()[program](["--from-json", section.source, "--doc", doc]) == 0, capsys.readouterr().err
    committed = (ROOT / doc).read_text(encoding="utf-8")
    rendered = (tmp_path / doc).read_text(encoding="utf-8")
    diff = "".join(difflib.unified_diff(committed.splitlines(True), rendered.splitlines(True), doc, "rendered", n=1))
    assert rendered == committed, f"{doc} is not what {section.source} renders (rerun its command):\n{diff[:3000]}"


def test_a_hand_edited_table_is_rendered_back(tmp_path, monkeypatch):
    """The check above is not vacuous: a changed figure in a section does not survive."""
    doc, source = "docs/benchmarks.md", "benchmarks/results-targets.json"
    for path in (doc, source):
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / path, tmp_path / path)
    text = (tmp_path / doc).read_text(encoding="utf-8")
    body = markdown.read_section(tmp_path / doc, "results-targets").body
    row = next(line for line in body.splitlines() if line.startswith("| 2d-1024 | 4 | 1 | float32 | opencl"))
    edited = row.rsplit("|", 2)[0] + "| 99.9 |"
    (tmp_path / doc).write_text(text.replace(row, edited), encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    assert cli.main(["bench", "--from-json", source, "--doc", doc]) == 0
    assert (tmp_path / doc).read_text(encoding="utf-8") == text


# ------------------------------------------------------------------ the section helper
BEGIN = "<!-- begin: table (generated by make table from t.json; do not edit) -->"


def test_replace_section_rewrites_only_its_section(tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text(f"# Doc\n\nbefore\n\n{BEGIN}\nold\n<!-- end: table -->\n\nafter\n", encoding="utf-8")
    assert markdown.replace_section(doc, "table", "| a |\n|---|\n| 1 |\n", "run it --json t2.json", "t2.json")
    assert doc.read_text(encoding="utf-8") == (
        "# Doc\n\nbefore\n\n<!-- begin: table (generated by run it --json t2.json from t2.json; do not edit) -->\n"
        "| a |\n|---|\n| 1 |\n<!-- end: table -->\n\nafter\n"
    )
    [section] = markdown.sections(doc.read_text(encoding="utf-8"))
    assert (section.name, section.command, section.source, section.body) == ("table", "run it --json t2.json", "t2.json", "| a |\n|---|\n| 1 |\n")
    assert not markdown.replace_section(doc, "table", "| a |\n|---|\n| 1 |\n", "run it --json t2.json", "t2.json")


@pytest.mark.parametrize(
    "text,match",
    [
        ("# Doc\n", "no section table"),
        (f"{BEGIN}\nold\n", "no line <!-- end: table -->"),
        (f"{BEGIN}\n<!-- end: table -->\n{BEGIN}\n<!-- end: table -->\n", "more than one section table"),
        ("<!-- begin: table (made by hand) -->\n<!-- end: table -->\n", "not like"),
    ],
    ids=["missing", "no-end", "twice", "bad-begin"],
)
def test_replace_section_refuses_and_leaves_the_file(tmp_path, text, match):
    doc = tmp_path / "doc.md"
    doc.write_text(text, encoding="utf-8")
    with pytest.raises(FlowlightError, match=match):
        markdown.replace_section(doc, "table", "new\n", "make table", "t.json")
    assert doc.read_text(encoding="utf-8") == text
    assert [p.name for p in tmp_path.iterdir()] == ["doc.md"]  # no temporary file left
