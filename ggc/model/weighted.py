"""Per component type, every way a rule applies, with its multiplicity: the transitions of the
exact Markov chain (``ggc analyze``) and of the counter abstractions (PRISM, JANI).

Unlike :meth:`ComponentTypes.unary_of`, which lists each distinct transition once, these tables
count every way a transition can happen — each ordered module pair, each (rule, side)
candidate — because exact probabilities need the multiplicities. An entry's weight is
``coefficient · w[rule] / W[label]`` (``thesis``) or ``coefficient · w[rule]`` (``ctmc``),
where ``w`` are the rule weights and ``W[l]`` the total weight of the (rule, side) candidates
of label ``l``; the tables themselves do not depend on the weights.

Semantics (docs/semantics.md §4, docs/simulate.md):

``thesis``: one attempt picks a module m (1/N), a (rule, side) candidate of its label
(``w/W``, each side counts), then a partner: for a construct another module uniformly
(1/(N − 1)), which must carry the other side's label and lie in another component; for a
destroy or communicate a neighbour of m uniformly (1/deg m), which must carry the other label.

``ctmc``: mass action as in the ``ssa`` engine: every ordered module pair whose labels match
``(lhs[0], lhs[1])`` fires at rate ``w`` (``w/2`` when ``lhs[0] == lhs[1]``: each unordered pair
once, orientation uniform); constructs need different components, edge rules an edge.
"""

from __future__ import annotations

from ggc.model.tables import Side
from ggc.model.types import ComponentTypes
from ggc.rules.ir import RuleKind

__all__ = ["SEMANTICS", "Semantics", "WeightedTransitions", "Unary", "Binary"]

Semantics = str
SEMANTICS: tuple[str, ...] = ("thesis", "ctmc")

#: (rule index, label of m, coefficient, free modules produced, non-free types produced)
Unary = tuple[int, int, float, int, tuple[int, ...]]
#: (rule index, label of m, coefficient, product type)
Binary = tuple[int, int, float, int]


class WeightedTransitions:
    """The weighted transitions of the component types of ``types`` with ``modules`` modules
    under ``semantics``, computed on first use and cached (``unary``, ``binary``)."""

    def __init__(self, types: ComponentTypes, semantics: Semantics, modules: int) -> None:
        if semantics not in SEMANTICS:
            raise ValueError(f"unknown semantics {semantics!r}; choose one of {', '.join(SEMANTICS)}")
        self.types = types
        self.semantics = semantics
        self.thesis = semantics == "thesis"
        self.modules = modules
        tables = types.tables
        # thesis: each side counts (m may play either side). Mass action: an ordered pair
        # (x, y) labelled (lhs[0], lhs[1]) with x on side 0; the mirror is the same module
        # pair, so side 1 is not listed again.
        sides = [[s for s in rows if self.thesis or s.side == 0] for rows in tables.sides]
        #: label of m -> its (rule, side) candidates among edge rules / among constructs.
        self.edge: list[list[Side]] = [[s for s in rows if s.kind is not RuleKind.CONSTRUCT] for rows in sides]
        self.cons: list[list[Side]] = [[s for s in rows if s.kind is RuleKind.CONSTRUCT] for rows in sides]
        self.sym = [a == b for a, b in tables.lhs]
        #: Per label, the labels its constructs need in the partner (a bit mask).
        self.cons_partners = [0] * tables.n_labels
        for lab, rows in enumerate(self.cons):
            for s in rows:
                self.cons_partners[lab] |= 1 << s.partner
        self.unary: dict[int, list[Unary]] = {}
        self.binary: dict[tuple[int, int], list[Binary]] = {}
        self._needs: dict[int, int] = {}

    def needs(self, t: int) -> int:
        """The labels that the constructs of type t's modules need in a partner (a bit mask)."""
        got = self._needs.get(t)
        if got is None:
            got = 0
            for lab in set(self.types.labels[t]):
                got |= self.cons_partners[lab]
            self._needs[t] = got
        return got

    def _coef_edge(self, ri: int, deg: int) -> float:
        if self.thesis:
            return 1.0 / (self.modules * deg)
        return 0.5 if self.sym[ri] else 1.0

    def _coef_cons(self, ri: int) -> float:
        if self.thesis:
            return 1.0 / (self.modules * (self.modules - 1))
        return 0.5 if self.sym[ri] else 1.0

    def unary_of(self, t: int) -> list[Unary]:
        """Edge rules with m and its partner in one component of type t."""
        got = self.unary.get(t)
        if got is not None:
            return got
        types = self.types
        labels, adj = types.labels[t], types.adj[t]
        acc: dict[tuple[int, int, int, tuple[int, ...]], float] = {}
        for m in range(len(labels)):
            deg = len(adj[m])
            for o in adj[m]:
                for s in self.edge[labels[m]]:
                    if labels[o] != s.partner:
                        continue
                    free, prod = types.applied_on_edge(t, m, o, s.new_own, s.new_partner, s.keeps_edge)
                    key = (s.rule, labels[m], free, prod)
                    acc[key] = acc.get(key, 0.0) + self._coef_edge(s.rule, deg)
        out = [(ri, lab, c, free, prod) for (ri, lab, free, prod), c in acc.items()]
        self.unary[t] = out
        return out

    def binary_of(self, t: int, u: int) -> list[Binary]:
        """Constructs with m in a component of type t and its partner in another component of
        type u."""
        key = (t, u)
        got = self.binary.get(key)
        if got is not None:
            return got
        types = self.types
        lt, lu = types.labels[t], types.labels[u]
        acc: dict[tuple[int, int, int], float] = {}
        has_u = types.has_mask[u]
        for a in range(len(lt)):
            if not self.cons_partners[lt[a]] & has_u:
                continue
            for b in range(len(lu)):
                for s in self.cons[lt[a]]:
                    if lu[b] != s.partner:
                        continue
                    tid = types.joined(t, u, a, b, s.new_own, s.new_partner)
                    k = (s.rule, lt[a], tid)
                    acc[k] = acc.get(k, 0.0) + self._coef_cons(s.rule)
        out = [(ri, lab, c, tid) for (ri, lab, tid), c in acc.items()]
        self.binary[key] = out
        return out
