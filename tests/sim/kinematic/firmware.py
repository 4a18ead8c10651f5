"""The files ``ggc firmware`` writes for a rule set, for the tests that run its controller."""

from __future__ import annotations

from ggc.emit import firmware
from ggc.layout import problem_from_target, solve
from ggc.rules.ir import RuleSet


def firmware_files(rs: RuleSet, source: str | None = None) -> dict[str, str]:
    """The C and JSON files of ``rs``, ports from the target's layout (the command's defaults)."""
    return firmware.convert(firmware.build_tables(rs, solve(problem_from_target(rs.target)), source))
