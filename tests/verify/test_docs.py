"""docs/verify.md shows the JSON schema the code validates against."""

from __future__ import annotations

import json
from pathlib import Path

from ggc.verify.report import JSON_SCHEMA

DOC = Path(__file__).resolve().parents[2] / "docs" / "verify.md"


def test_the_documented_schema_is_the_one_in_the_code() -> None:
    text = DOC.read_text(encoding="utf-8")
    marker = "<!-- schema: generated from ggc.verify.report.JSON_SCHEMA"
    start = text.index("```json\n", text.index(marker)) + len("```json\n")
    end = text.index("```", start)
    assert json.loads(text[start:end]) == JSON_SCHEMA


def test_the_pre_commit_hook_points_at_a_real_module() -> None:
    hooks = (DOC.parents[1] / ".pre-commit-hooks.yaml").read_text(encoding="utf-8")
    assert "entry: python -m ggc.commands.hook" in hooks
    from ggc.commands import hook

    assert hook.main([str(DOC.parents[1] / "grammars" / "snake5.gg")]) == 0
    assert hook.main([str(DOC.parents[1] / "grammars" / "snake5.gg"), "--forward-only"]) == 1
