"""Shared helpers for the analyser's tests: tiny hand-written rule sets."""

from __future__ import annotations

from ggc.rules.ir import RuleSet
from tests.sim.helpers import grammar, hand_ruleset

__all__ = ["dimer", "trimer", "grammar", "random_tree_rules"]


def dimer(w: float = 1.0) -> RuleSet:
    """Target a − b: the single irreversible rule A A ⇒ R − S."""
    return hand_ruleset([("a", "b")], [("construct", ("A", "A"), ("R", "S"), w, None)])


def trimer(m: float) -> RuleSet:
    """Target a − b − c with RSGP's rules at FRR m: A A ⇒ R − S (m), its reversal (1), and the
    final S A ⇒ T − U (m)."""
    return hand_ruleset([("a", "b"), ("b", "c")], [
        ("construct", ("A", "A"), ("R", "S"), m, None),
        ("destroy", ("R", "S"), ("A", "A"), 1.0, 1),
        ("construct", ("S", "A"), ("T", "U"), m, None),
    ])


def random_tree_rules(n: int, seed: int) -> RuleSet:
    from ggc.pipeline import compile_text
    from ggc.randtree import random_tree

    _nodes, edges = random_tree(n, seed)
    body = "\n".join(f"    {u} -- {v}" for u, v in edges)
    return compile_text(f"target t{n}s{seed} {{\n{body}\n}}\n").ruleset
