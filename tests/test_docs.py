"""The project's copy of the model contract is the team's contract."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONTRACT = Path(__file__).parent / "contract" / "DESIGN.md"
"""A copy of the team's shared/DESIGN.md, kept with the tests so that the check below runs
in any clone; it changes only when the team's contract does (then copy it anew)."""
SHARED = ROOT.parent / "shared" / "DESIGN.md"


def project_design() -> tuple[str, str]:
    """docs/DESIGN.md: (its opening comment, the body after it)."""
    copy = (ROOT / "docs" / "DESIGN.md").read_text(encoding="utf-8")
    assert copy.startswith("<!--") and "-->" in copy, "docs/DESIGN.md no longer opens with its comment"
    comment, body = copy.split("-->", 1)
    return comment, body.lstrip("\n")


def test_design_copy_is_the_shared_contract_then_the_projects_sections():
    """docs/DESIGN.md is append-only over the contract: the comment, the contract word for
    word, then the project's own sections, each heading marked "(added by the project)"."""
    _, body = project_design()
    shared = CONTRACT.read_text(encoding="utf-8")
    assert body.startswith(shared), "docs/DESIGN.md no longer holds the shared contract (tests/contract/DESIGN.md) word for word"
    extra = body[len(shared):]
    for line in extra.splitlines():
        if line.startswith("#"):
            assert "(added by the project)" in line, f"an unmarked section in docs/DESIGN.md: {line}"


@pytest.mark.skipif(not SHARED.is_file(), reason="the team's shared/DESIGN.md is not beside this checkout")
def test_the_kept_contract_is_the_teams():
    assert CONTRACT.read_text(encoding="utf-8") == SHARED.read_text(encoding="utf-8"), (
        "shared/DESIGN.md changed: copy it to tests/contract/DESIGN.md and to the head of docs/DESIGN.md")


def test_readme_python_snippet_runs_as_pasted(tmp_path):
    import re

    from helpers import python_script

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    snippets = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    assert snippets, "the README has no Python snippet"
    for number, code in enumerate(snippets):
        script = tmp_path.parent / f"{tmp_path.name}-snippet{number}.py"  # beside the folder it runs in
        script.write_text(code, encoding="utf-8")
        done = python_script(script, cwd=tmp_path, timeout=300)
        assert done.returncode == 0, f"the README snippet fails as pasted:\n{done.stderr[-2000:]}"
    assert (tmp_path / "room.exr").is_file()
