"""check() and check_rsgp() find each broken invariant."""

from __future__ import annotations

import dataclasses

from ggc.pipeline import compile_text
from ggc.rules.check import check, check_rsgp
from ggc.rules.ir import Rule, RuleKind, RuleSet

BASE = compile_text("target t { a -- b -- c; b -- d }").ruleset


def replace_rule(rs: RuleSet, rule_id: int, **changes: object) -> RuleSet:
    rules = tuple(dataclasses.replace(r, **changes) if r.id == rule_id else r for r in rs.rules)  # type: ignore[arg-type]
    return dataclasses.replace(rs, rules=rules)


def codes(violations: list) -> set[str]:  # type: ignore[type-arg]
    return {v.code for v in violations}


def test_rsgp_output_is_clean() -> None:
    assert check(BASE) == [] and check_rsgp(BASE) == []


def test_inexact_reversal() -> None:
    rev = BASE.reversal_rules[0]
    bad = replace_rule(BASE, rev.id, rhs=("zz", "A"))
    assert "inexact-reversal" in codes(check(bad))


def test_mirrored_reversal_is_exact() -> None:
    rev = BASE.reversal_rules[0]
    assert check(replace_rule(BASE, rev.id, lhs=rev.lhs[::-1], rhs=rev.rhs[::-1])) == []


def test_two_irreversible_and_reversed_final() -> None:
    first = BASE.forward_rules[0]
    assert "irreversible" in codes(check(replace_rule(BASE, first.id, irreversible=True)))
    final = BASE.final_rule
    assert final is not None
    extra = Rule(len(BASE.rules) + 1, RuleKind.DESTROY, final.rhs, final.lhs, 1, final.id)
    assert "irreversible" in codes(check(dataclasses.replace(BASE, rules=BASE.rules + (extra,))))


def test_bad_weight_ids_and_reverse_of() -> None:
    assert "weight" in codes(check(replace_rule(BASE, 1, weight=0)))
    assert "rule-ids" in codes(check(replace_rule(BASE, 2, id=7)))
    assert "reverse-of" in codes(check(replace_rule(BASE, BASE.reversal_rules[0].id, reverse_of=99)))


def test_rsgp_specific_invariants() -> None:
    dropped = dataclasses.replace(BASE, rules=BASE.forward_rules)
    assert check(dropped) == []  # a forward-only set is a valid rule set …
    assert "missing-reversal" in codes(check_rsgp(dropped))  # … but not RSGP output
    clash = replace_rule(BASE, 2, rhs=BASE.rules[0].rhs)
    assert "fresh-labels" in codes(check_rsgp(clash))


def test_target_must_be_a_tree() -> None:
    t = dataclasses.replace(BASE.target, edges=BASE.target.edges + (("a", "c"),))
    assert "target-tree" in codes(check(dataclasses.replace(BASE, target=t)))
