"""Analysis reports for the analyze writers' tests: snake5 with six modules, solved exactly, and
a report of a chain that does not surely complete (written by hand)."""

from __future__ import annotations

import math

from ggc.analyze.optimise import FrrOptimum
from ggc.analyze.report import AnalysisReport
from ggc.analyze.solve import Analysis, analyse
from ggc.model.chain import build_chain
from ggc.pipeline import compile_source
from tests.conftest import GRAMMARS


def snake_report(**options: object) -> AnalysisReport:
    """snake5, N = 6, thesis semantics, FRR 3, a curve of 11 points; ``options`` replace fields."""
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    chain = build_chain(rs, 6, "thesis")
    res = analyse(chain, 3, 11)
    fields: dict[str, object] = {"input": "snake5.gg", "ruleset": rs, "semantics": "thesis",
                                 "modules": 6, "states": chain.n_states, "time_unit": chain.time_unit,
                                 "frr": 3.0, "analysis": res}
    fields.update(options)
    return AnalysisReport(**fields)  # type: ignore[arg-type]


def incomplete_report() -> AnalysisReport:
    """A report whose chain completes with probability 0.5, and whose FRR search found nothing."""
    base = snake_report()
    res = Analysis("thesis", 6, 3.0, 10, 20, math.inf, math.inf, 0.5,
                   {"construct": math.inf, "destroy": 1.0, "communicate": 0.0, "forward": math.inf,
                    "reversal": 1.0})
    optimum = FrrOptimum(None, math.inf, None, math.inf, ((1, math.inf), (2, math.inf)))
    return snake_report(states=10, analysis=res, optimum=optimum, optimise_range=(1, 2),
                        ruleset=base.ruleset)
