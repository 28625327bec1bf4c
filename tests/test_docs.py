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
