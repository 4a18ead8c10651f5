"""ggc verify: an exhaustive model checker for graph-grammar rule sets.

Modules are identical, so a state is a multiset of component types (labelled trees up to
isomorphism, interned by their AHU canonical form); each type caches its transitions, and a
breadth-first search with parent pointers gives the shortest trace to every state. The types,
their transitions and the search are the shared model of :mod:`ggc.model`.

    types = ComponentTypes(ruleset)          # ggc.model: types and their transitions, built lazily
    result = verify_run(types, n)            # explore N modules, decide every property
    proof = prove_all_n(types)               # --all-n: the counter abstraction and z3

See docs/verify.md.
"""

from ggc.verify.alln import AllN, Claim, prove_all_n
from ggc.verify.properties import CHECKS, PROPERTIES, Finding, RunResult, verify_run

__all__ = ["verify_run", "RunResult", "Finding", "PROPERTIES", "CHECKS", "prove_all_n", "AllN", "Claim"]
