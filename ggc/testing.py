"""Hypothesis strategies for ggc's inputs, so that you can property-test your own code on them.

ggc's own property tests draw from these; they are installed with ggc so that a tool reading
targets or rule sets can be tested on the same inputs::

    from hypothesis import given
    from ggc.testing import rule_sets, target_trees

    @given(target_trees(max_modules=12))
    def test_my_tool_reads_every_target(tree):
        ...  # tree.text is .gg source; tree.edges the tree it describes

    @given(rule_sets(max_modules=8))
    def test_my_tool_runs_every_rsgp_grammar(ruleset):
        ...

* :func:`target_trees` — random target trees (degree at most 4, random docking ports) and a
  random but equivalent way of writing each in the .gg language (:class:`WrittenTree`);
* :func:`rule_sets` — the RSGP rule sets of such trees, as :func:`ggc.compile_text` makes them;
* :func:`hand_rule_sets` — rule sets with no RSGP structure at all (any kinds, labels, weights
  and reversals), for code that must cope with any :class:`~ggc.rules.ir.RuleSet`;
* :func:`gg_texts` — texts generated from the .gg grammar itself, mostly not valid targets (for
  fuzzing anything that reads .gg text).

Trees are drawn through hypothesis (not from a seed), so a failing example shrinks towards a
small tree written plainly. This module needs hypothesis, an optional dependency of ggc:
``pip install 'ggc-robotics[testing]'``.
"""

from __future__ import annotations

from dataclasses import dataclass

try:
    from hypothesis import strategies as st
    from hypothesis.errors import InvalidArgument
    from hypothesis.extra.lark import from_lark
except ImportError as exc:  # the library works without hypothesis; only this module needs it
    raise ImportError(
        "ggc.testing needs hypothesis, which is not installed: "
        "pip install 'ggc-robotics[testing]' (or pip install hypothesis)", name=exc.name) from exc
from lark import Lark

from ggc.dsl.parser import grammar_text
from ggc.pipeline import compile_text
from ggc.ports import PORTS
from ggc.randtree import random_ports, random_tree, tree_to_gg
from ggc.rules.ir import Rule, RuleKind, RuleSet, Target

__all__ = ["WrittenTree", "target_trees", "rule_sets", "hand_rule_sets", "gg_texts"]

#: The most neighbours a module may have: one per docking port.
_MAX_DEGREE = len(PORTS)


@dataclass(frozen=True, slots=True)
class WrittenTree:
    """A random target tree and one way of writing it.

    ``nodes`` are the module names in the order they joined the tree, ``edges`` the tree's
    edges as (earlier module, later module), ``ports`` per edge (same order) the docking port
    of each end or None, and ``text`` a .gg file with one target, ``name``, that describes
    exactly this tree and these ports (statement order, chains and separators may vary).
    """

    name: str
    nodes: tuple[str, ...]
    edges: tuple[tuple[str, str], ...]
    ports: tuple[tuple[str | None, str | None], ...]
    text: str


def target_trees(min_modules: int = 2, max_modules: int = 60, *, max_degree: int | None = None,
                 port_share: float | None = None, spelled: bool = True,
                 name: str = "t") -> st.SearchStrategy[WrittenTree]:
    """Random target trees of ``min_modules``–``max_modules`` modules, written in .gg.

    Parameters
    ----------
    min_modules, max_modules
        The size range (at least 2: a target has an edge).
    max_degree
        The most neighbours a module may have, 1–4 (default: drawn, 2–4; 1 allows only two
        modules).
    port_share
        The share of edges whose ends name docking ports, 0–1 (default: drawn from 0, ½ and 1).
        A module never uses a port twice, so every text compiles.
    spelled
        Whether the text may be written in a shuffled but equivalent way (statement order,
        chain splitting, separators, spacing, comments); False: one plain chain per branch.
    name
        The target's name.

    Raises
    ------
    hypothesis.errors.InvalidArgument
        At once, for a size range or degree no tree satisfies.
    """
    if not 2 <= min_modules <= max_modules:
        raise InvalidArgument(f"target_trees needs 2 <= min_modules <= max_modules, got "
                              f"min_modules={min_modules}, max_modules={max_modules}")
    if max_degree is not None and not 1 <= max_degree <= _MAX_DEGREE:
        raise InvalidArgument(f"max_degree={max_degree}: a module has 1 to {_MAX_DEGREE} neighbours")
    if max_degree == 1 and min_modules > 2:
        raise InvalidArgument("max_degree=1 allows only trees of two modules; "
                              f"min_modules={min_modules}")
    if port_share is not None and not 0.0 <= port_share <= 1.0:
        raise InvalidArgument(f"port_share={port_share} is not between 0 and 1")

    @st.composite
    def trees(draw: st.DrawFn) -> WrittenTree:
        n = draw(st.integers(min_modules, max_modules if max_degree != 1 else 2))
        degree = max_degree if max_degree is not None else (
            draw(st.integers(2, _MAX_DEGREE)) if n > 2 else 1)
        # Hypothesis's generator, not a seed: its choices shrink, so failures come out small.
        rng = draw(st.randoms(use_true_random=False))
        prefix = draw(st.sampled_from(["m", "x_", "Node"]))
        nodes, edges = random_tree(n, rng, max_degree=degree, prefix=prefix)
        share = port_share if port_share is not None else draw(st.sampled_from([0.0, 0.5, 1.0]))
        ports = random_ports(edges, rng, share=share)
        spelling = rng if spelled and draw(st.booleans()) else None
        text = tree_to_gg(name, edges, ports, seed=spelling, chains=draw(st.booleans()))
        return WrittenTree(name, tuple(nodes), tuple(edges), tuple(ports), text)

    return trees()


def rule_sets(min_modules: int = 2, max_modules: int = 12, *,
              frr: float | int | None = None) -> st.SearchStrategy[RuleSet]:
    """The RSGP rule sets of random target trees (:func:`target_trees`), compiled as
    :func:`ggc.compile_text` compiles a .gg file: forward rules in growth order, the last one
    irreversible, then the reversal of each other forward rule.

    ``frr`` is the Forward Reaction Rate of every rule set (default: drawn from 1, 2, 6 and
    20). The default size range keeps exhaustive tools (``ggc.verify``) fast.
    """
    if frr is not None and not frr > 0:
        raise InvalidArgument(f"frr={frr} is not a positive number")
    rates: st.SearchStrategy[float | int] = st.just(frr) if frr is not None else st.sampled_from([1, 2, 6, 20])

    @st.composite
    def compiled(draw: st.DrawFn) -> RuleSet:
        tree = draw(target_trees(min_modules, max_modules))
        return compile_text(tree.text, f"{tree.name}.gg", frr=draw(rates)).ruleset

    return compiled()


def hand_rule_sets(max_rules: int = 7, max_target: int = 5,
                   labels: tuple[str, ...] = ("A", "B", "C", "D")) -> st.SearchStrategy[RuleSet]:
    """Rule sets with no RSGP structure: 1–``max_rules`` rules of any kind between any of
    ``labels`` (the first is the free label), weights from ½ to 6, each rule but the first
    perhaps naming any rule as the one it reverses, the last rule irreversible, and a random
    target tree of 2–``max_target`` modules.

    Such rule sets may break the invariants :func:`ggc.rules.check.check` lists (a reversal
    need not undo the rule it names, labels may never be produced), so a rules.json of one is
    refused by ggc's loader; they are for code that takes any :class:`RuleSet` (engines,
    explorers) and must neither crash nor disagree with itself on them.
    """
    if max_rules < 1 or max_target < 2:
        raise InvalidArgument(f"hand_rule_sets needs max_rules >= 1 and max_target >= 2, got "
                              f"max_rules={max_rules}, max_target={max_target}")
    if not labels or len(set(labels)) != len(labels) or not all(labels):
        raise InvalidArgument(f"labels={labels!r}: give distinct, non-empty labels")
    label = st.sampled_from(labels)

    @st.composite
    def hand_written(draw: st.DrawFn) -> RuleSet:
        k = draw(st.integers(1, max_rules))
        rules = []
        for i in range(1, k + 1):
            kind = draw(st.sampled_from(list(RuleKind)))
            lhs = (draw(label), draw(label))
            rhs = (draw(label), draw(label))
            weight = draw(st.sampled_from([0.5, 1, 2, 3.25, 6]))
            reverse_of = draw(st.one_of(st.none(), st.integers(1, k))) if i > 1 else None
            rules.append(Rule(i, kind, lhs, rhs, weight, reverse_of, irreversible=i == k))
        size = draw(st.integers(2, max_target))
        nodes = tuple(f"v{j}" for j in range(size))
        edges = tuple((f"v{draw(st.integers(0, j - 1))}", f"v{j}") for j in range(1, size))
        return RuleSet(Target("hand", nodes, edges), tuple(rules), free_label=labels[0])

    return hand_written()


def gg_texts(grammar: Lark | None = None) -> st.SearchStrategy[str]:
    """Texts generated from the .gg grammar, token by token (``hypothesis.extra.lark.from_lark``):
    names drawn from a small pool that includes the keywords and setting names, ports both valid
    and not, numbers of every form the grammar takes, comments and separators. Tokens are not
    always spaced apart (``target`` and a name may run together, a comment may swallow the rest
    of its line), so texts are near-grammatical rather than grammatical, and most are not valid
    targets: a reader of .gg text should answer each with a result or a located error, never a
    crash.

    ``grammar`` is a lark parser of a variant of the grammar to draw from instead (terminals it
    does not have are left out).
    """
    parser = grammar if grammar is not None else Lark(grammar_text(), parser="lalr", lexer="contextual")
    names = st.sampled_from(["a", "b", "c", "d", "hip", "leg", "n", "target", "part", "frr", "modules",
                             "start", "N", "E", "S", "W", "Q", "x1", "_"])
    ends = st.tuples(names, st.sampled_from(["", ".N", ".E", ".S", ".W", ".Q"])).map("".join)
    simple_chain = st.lists(ends, min_size=2, max_size=5).flatmap(
        lambda chain: st.sampled_from([" -- ", "--", " --\t"]).map(lambda sep: sep.join(chain)))
    explicit = {
        "NAME": names,
        "INT": st.integers(0, 12).map(str),
        "SIGNED_NUMBER": st.sampled_from(["0", "1", "6", "-2", "2.5", "1e3", "+4"]),
        "COMMENT": st.just("# c"),
        "SIMPLE_CHAIN": simple_chain,
        "_SEP": st.sampled_from(["\n", ";", "\n\n", "\n  # c\n", " ;\n"]),
    }
    terminals = {t.name for t in parser.terminals}
    return from_lark(parser, explicit={k: v for k, v in explicit.items() if k in terminals})
