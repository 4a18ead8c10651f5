"""What every tool shares about module configurations: canonical forms of labelled trees and
one compilation of a rule set into per-label rule tables.

    tables = rule_tables(ruleset)               # interned labels, per-label (rule, side) rows
"""

from __future__ import annotations

from ggc.model.canon import Canon, SubtreeOracle, centres
from ggc.model.tables import FREE_CODE, RuleTables, Side, rule_tables

__all__ = [
    "Canon", "SubtreeOracle", "centres",
    "FREE_CODE", "RuleTables", "Side", "rule_tables",
]
