"""Sensing and docking: the growth point relayed (or not) to a wanderer that sees a structure,
the path it plans and follows, and the room a new seed's target must have."""

from __future__ import annotations

import numpy as np

from ggc.sim.engine import get_engine
from ggc.sim.kinematic import KinematicParams, World
from ggc.sim.kinematic.docking import target_clear_of, target_within_walls
from ggc.sim.kinematic.state import APPROACH, DOCKIN, W
from tests.sim.helpers import grammar

#: Our own embedding, so that a change in ggc.layout's solutions does not move these worlds.
OURS = KinematicParams(embedding="backtracking")


def _growing_world(min_size: int, kp: KinematicParams = OURS) -> World:
    """A hexapod world stepped until a structure of at least ``min_size`` modules has a growth
    point with an open port and a module wanders."""
    w = World(grammar("hexapod"), 23, kp, 1)
    m = w.modules
    for _ in range(20_000):
        w.step()
        for s in w.structures.values():
            w.assembly.refresh(s)
            if (len(s.members) >= min_size and len(s.growth) == 1 and not s.decomposing
                    and any(w.docking.port_open(s.growth[0], d) and not m.port_used[s.growth[0], d]
                            and m.port_reserved[s.growth[0], d] < 0 for d in range(4))
                    and np.any((m.beh == W) & (m.sid < 0) & ~m.box)):
                return w
    raise AssertionError("no growing structure")


def test_a_structure_module_relays_the_growth_point() -> None:
    # No destroys, so that the growth point stays in its structure during the approach.
    w = _growing_world(5, KinematicParams(embedding="backtracking", detach_rate=0.0))
    m = w.modules
    s = max(w.structures.values(), key=lambda t: len(t.members) if len(t.growth) == 1 else 0)
    g = s.growth[0]
    j = next(k for k in s.members if k != g)  # seen: a module that is not the growth point
    i = int(np.nonzero((m.beh == W) & (m.sid < 0) & ~m.box)[0][0])
    docked_before = len(s.members)
    assert w.docking.begin(i, j, w.time)
    assert m.beh[i] == APPROACH and m.a_target[i] == g and i in w.docking.fields
    # The plan leads to the approach point round the structure: it drives there and docks.
    errors: list[str] = []
    for _ in range(int(120 / w.p.dt)):
        w.step()
        errors.extend(w.check_invariants())
        if m.sid[i] >= 0 or m.beh[i] not in (APPROACH, DOCKIN):
            break
    assert errors == []
    assert m.sid[i] == s.sid and len(s.members) == docked_before + 1


def test_without_relay_only_the_growth_point_itself_answers() -> None:
    from ggc.sim.kinematic.engine import KinematicEngine
    from ggc.sim.kinematic.params import PLAYER_STAGE

    # The thesis's Player/Stage protocol: seeing another module of the structure is not enough.
    kp = KinematicParams(embedding="backtracking", detach_rate=0.0, relay=False)
    w = _growing_world(5, kp)
    m = w.modules
    s = max(w.structures.values(), key=lambda t: len(t.members) if len(t.growth) == 1 else 0)
    g = s.growth[0]
    j = next(k for k in s.members if k != g)
    i = int(np.nonzero((m.beh == W) & (m.sid < 0) & ~m.box)[0][0])
    interesting = w.docking.interesting()
    assert interesting[g] and not interesting[j]
    assert not w.docking.begin(i, j, w.time) and m.beh[i] == W
    assert w.docking.begin(i, g, w.time) and m.beh[i] == APPROACH and m.a_target[i] == g
    assert not PLAYER_STAGE.relay and not PLAYER_STAGE.seed_room
    eng = get_engine("kinematic-ps")
    assert isinstance(eng, KinematicEngine) and eng.name == "kinematic-ps" and eng.kparams == PLAYER_STAGE


def test_no_seed_where_its_target_would_overlap_another() -> None:
    w = _growing_world(2)
    s = next(iter(w.structures.values()))
    r = w.tables.seed_rules[0][0]
    j = int(np.nonzero(w.modules.sid < 0)[0][0])
    # Module j placed (positions are only read here) where a seed would have exactly the
    # existing structure's target footprint, walls permitting (that structure's seed did).
    at = np.array(s.origin) + w.node_cell[w.tables.rule_node[r][0]]
    w.modules.pos[j] = at
    assert not w.docking.target_fits(j, r)
    # Only the other structure is in the way: in an empty world, or with seed_room off, the
    # same place is accepted.
    empty = World(grammar("hexapod"), 23, OURS, 1)
    empty.modules.pos[j] = at
    assert not empty.structures and empty.docking.target_fits(j, r)
    loose = World(grammar("hexapod"), 23, KinematicParams(embedding="backtracking", seed_room=False), 1)
    loose.assembly.structures, loose.modules.pos = w.structures, w.modules.pos
    assert loose.docking.target_fits(j, r)
    # A seed under way (module k approaching module h, held for it) claims its footprint too.
    e = empty.modules
    k, h = (int(x) for x in np.nonzero(np.arange(empty.n) != j)[0][:2])
    e.pos[h] = at + (0.2, 0.0)
    e.beh[k], e.a_sid[k], e.a_target[k], e.a_rule[k] = APPROACH, -1, h, r
    assert not empty.docking.target_fits(j, r)


def test_target_room_keeps_the_gap_on_both_axes() -> None:
    gap = 1.467
    reach = 1.0 + gap  # centre distance of two cells with gap between them
    one = np.zeros((1, 2))
    o = np.array([5.0, 5.0])
    assert target_clear_of(o, one, gap, [])
    assert not target_clear_of(o, one, gap, [o])
    assert not target_clear_of(o, one, gap, [o + (reach - 1e-3, 0.0)])
    assert target_clear_of(o, one, gap, [o + (reach + 1e-3, 0.0)])
    # The gap is kept per axis (cells are squares): diagonally as close on both axes is too close.
    assert not target_clear_of(o, one, gap, [o + (reach - 1e-3, reach - 1e-3)])
    assert target_clear_of(o, one, gap, [o + (reach - 1e-3, reach + 1e-3)])
    # Every cell of both targets counts: two rows of three, side by side, need two cells more.
    row = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    for sign in (1.0, -1.0):
        assert not target_clear_of(o, row, gap, [o + (sign * (2.0 + reach - 1e-3), 0.0)])
        assert target_clear_of(o, row, gap, [o + (sign * (2.0 + reach + 1e-3), 0.0)])
    assert not target_clear_of(o, row, gap, [o + (9.0, 0.0), o + (0.0, reach - 1e-3)])
    # Bounding boxes that overlap are not enough: two L shapes nested diagonally keep the gap.
    ell = np.array([[0.0, k] for k in range(5)] + [[k, 0.0] for k in range(1, 5)])
    assert target_clear_of(o, ell, gap, [o + (reach + 1e-3, reach + 1e-3)])
    assert not target_clear_of(o, ell, gap, [o + (reach - 1e-3, reach - 1e-3)])


def test_target_within_walls_keeps_the_margin() -> None:
    margin = 1.467
    edge = 0.5 + margin  # the nearest a cell's centre may be to a wall
    row = np.array([[0.0, 0.0], [1.0, 0.0]])
    assert target_within_walls(row + (edge, 5.0), 10.0, margin)
    assert not target_within_walls(row + (edge - 1e-3, 5.0), 10.0, margin)
    assert target_within_walls(row + (10.0 - edge - 1.0, 10.0 - edge), 10.0, margin)
    assert not target_within_walls(row + (10.0 - edge - 1.0 + 1e-3, 5.0), 10.0, margin)
    assert not target_within_walls(row + (5.0, 10.0 - edge + 1e-3), 10.0, margin)
