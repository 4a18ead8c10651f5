"""The species network of a rule set, the counter abstraction the BNGL and Kappa writers
(:mod:`ggc.emit.bngl`, :mod:`ggc.emit.kappa`) write: one species per reachable structure (a
labelled tree, up to renaming modules), one reaction per way a rule turns species into species.

The rates are those of ggc's ``ssa`` engine: every matching module pair (construct) or matching
edge (destroy, communicate) fires at the rule's weight; a rule whose two left-hand labels are
equal matches each module pair once. So a reaction's rate constant is the rule's weight times
how many matching pairs one reactant molecule (pair) offers; for two molecules of the same
species the simulators' 1/2 symmetry factor on ``S + S`` gives per unordered molecule pair
exactly that multiplicity.

Reachable structures are found by closure from N free modules (two structures combine when
their sizes add up to at most N), bounded by ``max_species``; species are numbered in the order
the closure finds them.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import TOO_MANY_SPECIES
from ggc.model.canon import Canon
from ggc.rules.ir import RuleKind, RuleSet

__all__ = ["Species", "Reaction", "Network", "counter_abstraction"]


@dataclass(frozen=True, slots=True)
class Species:
    """A structure: labels of its modules and its edges (module indices)."""

    labels: tuple[str, ...]
    edges: tuple[tuple[int, int], ...]

    @property
    def size(self) -> int:
        return len(self.labels)


@dataclass(frozen=True, slots=True)
class Reaction:
    rule_id: int
    reactants: tuple[int, ...]  # species indices, 1 or 2
    products: tuple[int, ...]
    multiplicity: float  # rate constant = rule weight x multiplicity


@dataclass(frozen=True, slots=True)
class Network:
    """The species and reactions of ``ruleset`` reachable with ``modules`` modules."""

    ruleset: RuleSet
    modules: int
    species: tuple[Species, ...]
    reactions: tuple[Reaction, ...]
    complete: tuple[int, ...]  # species isomorphic to the target
    free: int


def _adjacency(n: int, edges: list[tuple[int, int]] | tuple[tuple[int, int], ...]) -> list[list[int]]:
    adj: list[list[int]] = [[] for _ in range(n)]
    for u, v in edges:
        adj[u].append(v)
        adj[v].append(u)
    return adj


def _components(labels: list[str], edges: list[tuple[int, int]]) -> list[Species]:
    n = len(labels)
    adj = _adjacency(n, edges)
    seen = [-1] * n
    out = []
    for s in range(n):
        if seen[s] >= 0:
            continue
        order = [s]
        seen[s] = s
        for v in order:
            for w in adj[v]:
                if seen[w] < 0:
                    seen[w] = s
                    order.append(w)
        idx = {v: i for i, v in enumerate(order)}
        es = tuple((idx[u], idx[v]) for u, v in edges if u in idx and v in idx)
        out.append(Species(tuple(labels[v] for v in order), es))
    return out


def counter_abstraction(rs: RuleSet, n_modules: int, max_species: int = 20000) -> Network:
    """Species and reactions reachable from ``n_modules`` free modules (GgcError past
    ``max_species``)."""
    # Species are labelled trees up to isomorphism: one intern table (ggc.model.canon) per call.
    canon = Canon()
    label_ids: dict[str, int] = {}

    def canonical(sp: Species) -> int:
        return canon.key([label_ids.setdefault(lab, len(label_ids)) for lab in sp.labels], _adjacency(sp.size, sp.edges))

    def shape(sp: Species) -> int:
        return canon.shape(_adjacency(sp.size, sp.edges))

    target_shape = shape(Species(tuple("" for _ in rs.target.nodes),
                                 tuple((rs.target.nodes.index(u), rs.target.nodes.index(v))
                                       for u, v in rs.target.edges)))
    index: dict[int, int] = {}
    species: list[Species] = []
    reactions: dict[tuple[int, tuple[int, ...], tuple[int, ...]], float] = {}

    def intern(sp: Species) -> int:
        key = canonical(sp)
        if key not in index:
            if len(species) >= max_species:
                raise GgcError(Diagnostic(
                    f"the counter abstraction has more than {max_species} species",
                    TOO_MANY_SPECIES, hint="raise --max-species or use fewer --modules"))
            index[key] = len(species)
            species.append(sp)
            queue.append(index[key])
        return index[key]

    queue: deque[int] = deque()
    free = intern(Species((rs.free_label,), ()))
    edge_rules = [r for r in rs.rules if r.kind is not RuleKind.CONSTRUCT]
    constructs = [r for r in rs.rules if r.kind is RuleKind.CONSTRUCT]
    done: list[int] = []

    def add(rule_id: int, reac: tuple[int, ...], prods: list[int], mult: float) -> None:
        key = (rule_id, tuple(sorted(reac)), tuple(sorted(prods)))
        reactions[key] = reactions.get(key, 0.0) + mult

    while queue:
        i = queue.popleft()
        sp = species[i]
        # Edge rules inside one structure.
        for r in edge_rules:
            sym = 2.0 if r.lhs[0] == r.lhs[1] else 1.0
            for u, v in sp.edges:
                for x, y in ((u, v), (v, u)):
                    if sp.labels[x] != r.lhs[0] or sp.labels[y] != r.lhs[1]:
                        continue
                    labels = list(sp.labels)
                    labels[x], labels[y] = r.rhs
                    edges = list(sp.edges)
                    if r.kind is RuleKind.DESTROY:
                        edges.remove((u, v))
                    prods = [intern(c) for c in _components(labels, edges)]
                    add(r.id, (i,), prods, 1.0 / sym)
        # Constructions between this structure and every one found so far (and itself).
        for j in [*done, i]:
            other = species[j]
            if sp.size + other.size > n_modules or (i == j and 2 * sp.size > n_modules):
                continue
            for r in constructs:
                sym = 2.0 if r.lhs[0] == r.lhs[1] else 1.0
                for first, second in ((sp, other), (other, sp)):
                    for x in range(first.size):
                        if first.labels[x] != r.lhs[0]:
                            continue
                        for y in range(second.size):
                            if second.labels[y] != r.lhs[1]:
                                continue
                            labels = list(first.labels) + list(second.labels)
                            off = first.size
                            labels[x], labels[off + y] = r.rhs
                            edges = list(first.edges) + [(a + off, b + off) for a, b in second.edges]
                            edges.append((x, off + y))
                            prod = intern(Species(tuple(labels), tuple(edges)))
                            # Per molecule pair: both orientations of the two molecules count.
                            add(r.id, (i, j), [prod], 1.0 / sym)
        done.append(i)
    complete = tuple(k for k, sp in enumerate(species) if sp.size == rs.target.size and shape(sp) == target_shape)
    rxns = tuple(Reaction(rid, reac, prods, mult) for (rid, reac, prods), mult in sorted(reactions.items()))
    return Network(rs, n_modules, tuple(species), rxns, complete, free)
