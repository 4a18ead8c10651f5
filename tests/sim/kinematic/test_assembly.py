"""Rules and structures on their own: the compiled rule tables against the embedding, a seed
and a join building the embedding's geometry, destroys freeing modules away from their
structure, and ASA's broadcasts at multiples of MSI."""

from __future__ import annotations

import numpy as np
import pytest

from ggc.rules.ir import Provenance, Rule, RuleKind, RuleSet, Step, Target
from ggc.sim.engine import ASAParams
from ggc.sim.kinematic import KinematicParams, World
from ggc.sim.kinematic.asa import SeedBroadcasts
from ggc.sim.kinematic.assembly import Structure, docking_tables
from ggc.sim.kinematic.embedding import STEP, embed_backtracking
from ggc.sim.kinematic.state import DOCKED, LEAVE
from tests.sim.helpers import grammar

OURS = KinematicParams(embedding="backtracking")


def _free_first() -> RuleSet:
    """A chain a - b - c whose second construction has the free module on side 0."""
    def built(u: str, v: str) -> Provenance:
        return Provenance(Step.CONSTRUCT, (u, v))

    t = Target("t3", ("a", "b", "c"), (("a", "b"), ("b", "c")))
    return RuleSet(t, (
        Rule(1, RuleKind.CONSTRUCT, ("A", "A"), ("x", "y"), 2, provenance=built("a", "b")),
        Rule(2, RuleKind.CONSTRUCT, ("A", "y"), ("z", "w"), 3, provenance=built("c", "b")),
        Rule(3, RuleKind.DESTROY, ("z", "w"), ("A", "y"), 1, reverse_of=2, provenance=built("c", "b")),
        Rule(4, RuleKind.COMMUNICATE, ("x", "w"), ("x", "x"), 1, irreversible=True)))


@pytest.mark.parametrize("name", ["snake5", "hexapod", "free-first"])
def test_rule_tables_point_each_construction_at_its_embedding_cell(name: str) -> None:
    rs = _free_first() if name == "free-first" else grammar(name)
    emb = embed_backtracking(rs.target)
    t = docking_tables(rs, emb)
    nodes = rs.target.nodes
    cell = {v: np.array(emb.cell_of(v)) for v in nodes}
    built = []
    for label, entries in enumerate(t.join):
        assert t.has_join[label] == bool(entries)
        for r, side, d, w in entries:
            assert t.rule_lhs[r][side] == label and t.rule_lhs[r][1 - side] == t.free
            here, there = nodes[t.rule_node[r][side]], nodes[t.rule_node[r][1 - side]]
            assert tuple(cell[there] - cell[here]) == STEP[d] and w == rs.rules[r].weight
            built.append(r)
    for r, d, _ in t.seed_rules:
        assert t.rule_lhs[r] == (t.free, t.free)
        u, v = nodes[t.rule_node[r][0]], nodes[t.rule_node[r][1]]
        assert tuple(cell[v] - cell[u]) == STEP[d]
        built.append(r)
    assert sorted(built) == [i for i, r in enumerate(rs.rules) if r.kind is RuleKind.CONSTRUCT]
    # Every in-structure rule can fire from either end of a docked pair.
    for i, rule in enumerate(rs.rules):
        if rule.kind is not RuleKind.CONSTRUCT:
            a, b = t.rule_lhs[i]
            assert (i, False) in t.inner[(a, b)] and (i, True) in t.inner[(b, a)]


def test_attach_builds_the_embedding_and_destroys_free_modules_away_from_it() -> None:
    w = World(grammar("snake5"), 4, OURS, 1)
    m, t, a = w.modules, w.tables, w.assembly
    j, i, k = 0, 1, 2
    m.pos[3] = (1.0, 1.0)  # out of the way
    # A seed: i in the docking cell at port d0 of j (held, squared up, as a docking leaves it).
    r0, d0, _ = t.seed_rules[0]
    m.pos[j] = (w.side / 2, w.side / 2)
    m.box[j] = True
    m.pos[i] = m.pos[j] + STEP[d0]
    a.attach(i, j, r0, d0)
    s = w.structures[m.sid[j]]
    assert s.seed and s.members == [j, i] and s.edges == {(j, i)}
    assert m.beh[j] == m.beh[i] == DOCKED and m.port_used[j, d0] and m.port_used[i, (d0 + 2) % 4]
    assert (m.label[j], m.label[i]) == t.rule_rhs[r0]
    # A join at i's growth port.
    a.refresh(s)
    assert s.growth == [i]
    r1, side, d1, _ = t.join[m.label[i]][0]
    m.pos[k] = m.pos[i] + STEP[d1]
    a.attach(k, i, r1, d1)
    assert s.members == [j, i, k] and m.label[k] == t.rule_rhs[r1][1 - side]
    assert w.check_invariants() == [] and a.dockings == 2 and a.applied[[r0, r1]].tolist() == [1, 1]
    # The destroy on i-k frees k, which slides out away from i.
    r2 = next(r for r, swapped in t.inner[(int(m.label[i]), int(m.label[k]))]
              if not swapped and t.rule_kind[r] is RuleKind.DESTROY)
    a.apply_inner(s, r2, i, k)
    assert sorted(s.members) == [j, i] and s.edges == {(j, i)} and m.sid[k] == -1 and m.label[k] == t.free
    assert m.beh[k] == LEAVE and STEP[m.l_dir[k]] == tuple(m.pos[k] - m.pos[i])
    assert not m.port_used[k].any() and not m.port_used[i, d1] and w.check_invariants() == []
    # The seed's destroy frees both: the structure dies, each slides away from the other.
    r3 = next(r for r, swapped in t.inner[(int(m.label[j]), int(m.label[i]))]
              if not swapped and t.rule_kind[r] is RuleKind.DESTROY)
    a.apply_inner(s, r3, j, i)
    assert not w.structures and (m.sid[[j, i]] == -1).all() and (m.beh[[j, i]] == LEAVE).all()
    assert STEP[m.l_dir[j]] == tuple(m.pos[j] - m.pos[i]) == tuple(-np.array(STEP[m.l_dir[i]]))


def test_seeds_broadcast_at_multiples_of_msi() -> None:
    w = World(grammar("snake5"), 8, OURS, 1)
    a = w.assembly
    a.structures[0] = Structure(0, (0.0, 0.0), [0, 1, 2], set(), seed=True)
    a.structures[1] = Structure(1, (0.0, 0.0), [3, 4], set(), seed=True)
    a.structures[2] = Structure(2, (0.0, 0.0), [5, 6], set(), seed=False)  # split off: silent
    for s in a.structures.values():
        s.dirty = False
    b = SeedBroadcasts(ASAParams(msi=60.0, mpp=1.0), w.rng, a)
    b.after_step(59.9, 0.1)
    assert (b.sent, b.received) == (0, 0)
    b.after_step(60.0, 0.1)
    assert (b.sent, b.received) == (2, 2)
    # The smaller seed decomposes (its rules are recomputed), the larger one does not.
    assert a.structures[1].decomposing and a.structures[1].dirty
    assert not a.structures[0].decomposing and not a.structures[0].dirty
    b.after_step(60.1, 0.1)
    assert b.sent == 2
