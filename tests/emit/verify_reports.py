"""Two verify reports of the star target (nine modules) for the report writers' tests: the RSGP
rule set passes, its forward rules alone fail three properties with traces."""

from __future__ import annotations

from ggc.pipeline import compile_source
from ggc.verify.report import Report
from ggc.verify.run import run
from tests.conftest import GRAMMARS


def star_reports() -> tuple[Report, Report]:
    """(passing, failing) reports of grammars/star.gg for N = 9."""
    rs = compile_source(str(GRAMMARS / "star.gg")).ruleset
    n = rs.target.size
    return (run(rs, modules=(n, n), input_name="star.gg"),
            run(rs.without_reversals(), modules=(n, n), input_name="star.gg"))
