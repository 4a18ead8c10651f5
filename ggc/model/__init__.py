"""What every tool shares about module configurations: canonical forms of labelled trees,
one compilation of a rule set into per-label rule tables, component types with their cached
transitions, states as count vectors, and one exploration of the reachable states.

    tables = rule_tables(ruleset)               # interned labels, per-label (rule, side) rows
    types = ComponentTypes(ruleset)             # component types and their transitions (lazy)
    ex = explore(types, n)                      # the verifier's view: distinct successors, parents
    chain = build_chain(ruleset, n, "thesis")   # the analyser's view: every move, weighted

The chain (numpy arrays) and the graph analyses (scipy) load on first use; the rest is pure
Python.
"""

from __future__ import annotations

from ggc._lazy import lazy_getattr
from ggc.model.canon import Canon, SubtreeOracle, centres
from ggc.model.explore import (
    Exploration,
    State,
    StateLimit,
    WeightedExploration,
    explore,
    explore_weighted,
    search,
    successors,
)
from ggc.model.tables import FREE_CODE, RuleTables, Side, rule_tables
from ggc.model.types import FREE, ComponentTypes, Transition, Witness
from ggc.model.weighted import SEMANTICS, WeightedTransitions

_LAZY = {
    "Chain": "ggc.model.chain",
    "ChainTooLarge": "ggc.model.chain",
    "build_chain": "ggc.model.chain",
    "state_graph": "ggc.model.graph",
    "can_reach": "ggc.model.graph",
    "bottom_sccs": "ggc.model.graph",
}

__all__ = [
    "Canon", "SubtreeOracle", "centres",
    "FREE_CODE", "RuleTables", "Side", "rule_tables",
    "FREE", "ComponentTypes", "Transition", "Witness",
    "SEMANTICS", "WeightedTransitions",
    "State", "Exploration", "StateLimit", "WeightedExploration", "explore", "explore_weighted",
    "search", "successors",
    *_LAZY,
]

__getattr__ = lazy_getattr("ggc.model", _LAZY)
