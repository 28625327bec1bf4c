"""The project's copy of the model contract is the team's contract."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "DESIGN.md"


@pytest.mark.skipif(not SHARED.is_file(), reason="the team's shared/DESIGN.md is not beside this checkout")
def test_design_copy_is_the_shared_contract():
    copy = (ROOT / "docs" / "DESIGN.md").read_text(encoding="utf-8")
    shared = SHARED.read_text(encoding="utf-8")
    # the copy is a comment, then the contract word for word, then the project's own
    # sections, each marked "(added by the project)"
    assert copy.startswith("<!--") and "-->" in copy
    body = copy.split("-->", 1)[1].lstrip("\n")
    assert body.startswith(shared), "docs/DESIGN.md no longer holds shared/DESIGN.md word for word"
    extra = body[len(shared):]
    for line in extra.splitlines():
        if line.startswith("#"):
            assert "(added by the project)" in line, f"an unmarked section in docs/DESIGN.md: {line}"


def test_readme_python_snippet_runs_as_pasted(tmp_path):
    import re
    import subprocess
    import sys

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    snippets = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    assert snippets, "the README has no Python snippet"
    for code in snippets:
        done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, f"the README snippet fails as pasted:\n{done.stderr[-2000:]}"
    assert (tmp_path / "room.exr").is_file()
