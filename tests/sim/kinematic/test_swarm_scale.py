"""The linear-cost parts of the firmware world's Python methods (the reference the native world,
test_native_world.py, is compared with; these tests run them with ``native`` None) give exactly
what the implementations before them gave: a seeded world run side by side with one that uses the earlier methods (copied here as
the reference) has byte-identical HAL inputs and outputs at every step and the same final state;
path plans equal the per-obstacle loop's on every plan a run makes; and the cell-list queries
that motion can use equal the scans of all modules."""

from __future__ import annotations

from collections import defaultdict
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

import ggc.sim.kinematic.swarm as swarm
from ggc.pipeline import compile_source
from ggc.sim.kinematic.collision import NEAR, R_DISC, footprint_clear
from ggc.sim.kinematic.controller import BROADCAST, INBOX_MAX, MSG, RADIO, Config, Controller, load_controller
from ggc.sim.kinematic.neighbours import ALIGN_TOL, CellIndex, align_target
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.planning import PLAN_CLEAR, PLAN_H, PLAN_MARGIN, PathField, plan_path
from ggc.sim.kinematic.swarm import SwarmWorld
from tests.conftest import GRAMMARS
from tests.sim.kinematic.firmware import firmware_files

STEPS = 500
#: Frequent broadcasts (ASA every 2 s, seed claims every 0.2 s), so that radio traffic is heavy.
CONFIG = Config(msi=2.0, claim_period=0.2)


@pytest.fixture(scope="module")
def hexapod(tmp_path_factory) -> Controller:
    folder = tmp_path_factory.mktemp("fw")
    rs = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset
    for name, text in firmware_files(rs, "hexapod.gg").items():
        (folder / name).write_text(text, encoding="utf-8")
    return load_controller(folder)


class Reference(SwarmWorld):
    """The firmware world with the message delivery, broadcast expansion and structures of
    before (a Python loop per broadcast, a sort and a binary search per delivery, a Python loop
    per structure member)."""

    def _deliver(self) -> None:
        hin = self.hal_in
        hin["n_in"] = 0
        due = self._queue.pop(self.steps, [])
        if not due:
            return
        msgs = np.concatenate(due)
        dst = msgs["dst"].astype(np.int64)
        ok = self.alive[dst]
        wired = msgs["port"] < 4
        src = msgs["src"].astype(np.int64)
        port = np.minimum(msgs["port"].astype(np.int64), 3)
        ok &= ~wired | (self.link[dst, port] == src)
        msgs = msgs[ok]
        dst = dst[ok]
        if not len(msgs):
            return
        order = np.argsort(dst, kind="stable")
        msgs, dst = msgs[order], dst[order]
        start = np.searchsorted(dst, dst, side="left")
        rank = np.arange(len(dst)) - start
        keep = rank < INBOX_MAX
        self.dropped += int((~keep).sum())
        self.delivered += int(keep.sum())
        msgs, dst, rank = msgs[keep], dst[keep], rank[keep]
        hin["inbox"][dst, rank] = msgs
        counts = np.bincount(dst, minlength=self.n)
        hin["n_in"] = np.minimum(counts, INBOX_MAX).astype(np.uint8)

    def _expand_broadcasts(self, radio: npt.NDArray[Any]) -> npt.NDArray[Any]:
        uni = radio[radio["dst"] != BROADCAST]
        parts = [uni]
        for m in radio[radio["dst"] == BROADCAST]:
            src = int(m["src"])
            to = np.nonzero(self.alive)[0]
            if self.radio_range is not None:
                to = to[np.hypot(*(self.pos[to] - self.pos[src]).T) <= self.radio_range]
            to = to[to != src]
            copies = np.repeat(m[None], len(to))
            copies["dst"] = to.astype(np.uint16)
            parts.append(copies)
        return np.concatenate(parts) if len(parts) > 1 else uni

    def structures(self) -> list[list[int]]:
        i, p = np.nonzero(self.link >= 0)
        if not len(i):
            return []
        j = self.link[i, p]
        g = coo_matrix((np.ones(len(i)), (i, j)), shape=(self.n, self.n))
        _, comp = connected_components(g, directed=False)
        groups: dict[int, list[int]] = defaultdict(list)
        for k in np.unique(np.concatenate([i, j])).tolist():
            groups[int(comp[k])].append(k)
        return sorted((sorted(v) for v in groups.values()), key=lambda s: (-len(s), s))


def reference_plan_path(goal, window, obstacles, side) -> PathField:
    """plan_path as it was, with one pass over the lattice per obstacle."""
    pts = np.vstack([window, goal[None, :]])
    lo = np.maximum(pts.min(axis=0) - PLAN_MARGIN, R_DISC)
    hi = np.minimum(pts.max(axis=0) + PLAN_MARGIN, side - R_DISC)
    k_lo = np.ceil((lo - goal) / PLAN_H - 1e-9).astype(np.int64)
    k_hi = np.floor((hi - goal) / PLAN_H + 1e-9).astype(np.int64)
    base = goal + k_lo * PLAN_H
    nx, ny = int(k_hi[0] - k_lo[0]) + 1, int(k_hi[1] - k_lo[1]) + 1
    gx = base[0] + PLAN_H * np.arange(nx)
    gy = base[1] + PLAN_H * np.arange(ny)
    reach = 0.5 + R_DISC + PLAN_CLEAR
    inwin = np.all(obstacles >= lo - reach, axis=1) & np.all(obstacles <= hi + reach, axis=1)
    free = np.ones((nx, ny), dtype=bool)
    for c in obstacles[inwin]:
        dx = np.maximum(np.abs(gx - c[0]) - 0.5, 0.0)
        dy = np.maximum(np.abs(gy - c[1]) - 0.5, 0.0)
        free &= (dx[:, None] ** 2 + dy[None, :] ** 2) >= (R_DISC + PLAN_CLEAR) ** 2
    gi, gj = int(-k_lo[0]), int(-k_lo[1])
    free[gi, gj] = True
    dist = np.full((nx, ny), np.inf)
    dist[gi, gj] = 0.0
    front = np.zeros((nx, ny), dtype=bool)
    front[gi, gj] = True
    level = 0.0
    while front.any():
        level += 1.0
        grow = front.copy()
        grow[1:, :] |= front[:-1, :]
        grow[:-1, :] |= front[1:, :]
        grow[:, 1:] |= front[:, :-1]
        grow[:, :-1] |= front[:, 1:]
        diag = np.zeros_like(front)
        diag[1:, 1:] |= front[:-1, :-1] & free[:-1, 1:] & free[1:, :-1]
        diag[:-1, :-1] |= front[1:, 1:] & free[1:, :-1] & free[:-1, 1:]
        diag[1:, :-1] |= front[:-1, 1:] & free[:-1, :-1] & free[1:, 1:]
        diag[:-1, 1:] |= front[1:, :-1] & free[1:, 1:] & free[:-1, :-1]
        front = (grow | diag) & free & np.isinf(dist)
        dist[front] = level
    return PathField(base, dist, goal.copy())


class Checks:
    """Counts what the run exercised, so that a test cannot pass on a run that did nothing."""

    def __init__(self) -> None:
        self.plans = 0
        self.clear_calls = 0


@pytest.fixture()
def checked(monkeypatch) -> Checks:
    """Every plan_path and footprint_clear call of the firmware world also runs the reference
    (the per-obstacle loop; the scan of all modules) and must give the same answer."""
    seen = Checks()

    def plan(goal, window, obstacles, side):
        new = plan_path(goal, window, obstacles, side)
        ref = reference_plan_path(goal, window, obstacles, side)
        assert np.array_equal(new.dist, ref.dist) and np.array_equal(new.base, ref.base)
        seen.plans += 1
        return new

    def clear(pos, box, side, k, at, as_box, index=None):
        scan = footprint_clear(pos, box, side, k, at, as_box)
        assert footprint_clear(pos, box, side, k, at, as_box, CellIndex(pos)) == scan
        if index is not None:
            assert footprint_clear(pos, box, side, k, at, as_box, index) == scan
        seen.clear_calls += 1
        return scan

    monkeypatch.setattr(swarm, "plan_path", plan)
    monkeypatch.setattr(swarm, "footprint_clear", clear)
    return seen


def _same_state(a: SwarmWorld, b: SwarmWorld) -> None:
    for name in ("pos", "th", "box", "alive", "link", "made", "state", "ledger", "mode", "distance",
                 "d_status", "d_goal", "modules"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.sent, a.lost, a.delivered, a.dropped) == (b.sent, b.lost, b.delivered, b.dropped)
    assert dict(a.applied) == dict(b.applied)
    assert a.structures() == b.structures() and a.largest() == b.largest()


@pytest.mark.parametrize("kw", [{}, {"loss": 0.1, "latency": 0.2, "radio_range": 6.0}],
                         ids=["whole-arena radio", "loss, latency and range"])
def test_the_world_is_byte_identical_to_the_reference(hexapod, checked, kw) -> None:
    params = KinematicParams(arena=24.0)
    new = SwarmWorld(hexapod, 120, params, 5, CONFIG, **kw)
    ref = Reference(hexapod, 120, params, 5, CONFIG, **kw)
    new.native = ref.native = None
    for _ in range(STEPS):
        new.step()
        ref.step()
        assert new.hal_in.tobytes() == ref.hal_in.tobytes(), f"step {new.steps}"
        assert new.hal_out.tobytes() == ref.hal_out.tobytes(), f"step {new.steps}"
    _same_state(new, ref)
    # The run exercised what changed: broadcasts, structures, plans.
    assert ref.delivered > 2 * ref.sent and ref.structures() and ref.largest() >= 3
    assert checked.plans > 0  # (a square's slide test is rarer: the cell-list test covers it)


@pytest.mark.parametrize("radio_range", [None, 3.0])
def test_delivery_and_broadcasts_equal_the_reference_on_crowded_queues(hexapod, radio_range) -> None:
    """Queues far fuller than a run makes (inboxes overflow): the same inboxes, counts and
    drops, and the same expanded broadcasts in the same order."""
    rng = np.random.default_rng(11)
    params = KinematicParams(arena=16.0)
    new = SwarmWorld(hexapod, 40, params, 2, radio_range=radio_range)
    ref = Reference(hexapod, 40, params, 2, radio_range=radio_range)
    for w in (new, ref):
        w.kill(3)
        w.link[5, 1], w.link[6, 3] = 6, 5
    for step in range(1, 30):
        m = np.zeros(int(rng.integers(0, 400)), dtype=MSG)
        m["src"] = rng.integers(0, 40, len(m))
        m["dst"] = np.where(rng.random(len(m)) < 0.2, BROADCAST, rng.integers(0, 40, len(m)))
        m["port"] = rng.choice([0, 1, 2, 3, RADIO], len(m))
        m["type"] = rng.integers(0, 256, len(m))
        m["data"] = rng.integers(0, 256, (len(m), 16))
        radio = m[m["port"] == RADIO]
        expanded = new._expand_broadcasts(radio)
        assert expanded.tobytes() == ref._expand_broadcasts(radio).tobytes()
        unicast = m[m["dst"] != BROADCAST]
        for w in (new, ref):
            w.steps = step
            w._queue[step] = [unicast, expanded[: len(expanded) // 2], expanded[len(expanded) // 2:]]
            w._deliver()
        assert new.hal_in.tobytes() == ref.hal_in.tobytes()
        assert (new.delivered, new.dropped) == (ref.delivered, ref.dropped)
    assert ref.dropped > 0 and ref.delivered > 0


class Scanning(SwarmWorld):
    """The firmware world with motion's neighbour queries as they were: the connectors' guides
    (``_align``) and the slide test of a square that cannot turn scan every module."""

    def _align(self, i: int) -> None:
        axis = (int(self.d_port[i]) + int(self.d_o[i])) % 4
        c = self.d_goal[i] + swarm._STEP[axis]
        near = np.nonzero(self.box & self.alive & (np.abs(self.pos - c).max(axis=1) < 0.01))[0]
        near = near[near != i]
        if len(near):
            self.d_goal[i] = self.pos[near[0]] - swarm._STEP[axis]


def _scan_clear(pos, box, side, k, at, as_box, index=None):  # type: ignore[no-untyped-def]
    return footprint_clear(pos, box, side, k, at, as_box)


def test_motion_with_the_cell_list_is_the_same_trajectory(hexapod, monkeypatch) -> None:
    params = KinematicParams(arena=24.0)
    new = SwarmWorld(hexapod, 120, params, 7, CONFIG)
    ref = Scanning(hexapod, 120, params, 7, CONFIG)
    new.native = ref.native = None
    aligned = 0
    for _ in range(STEPS):
        goal = ref.d_goal.copy()
        new.step()
        with monkeypatch.context() as m:
            m.setattr(swarm, "footprint_clear", _scan_clear)
            ref.step()
        aligned += int(np.count_nonzero(np.any(ref.d_goal != goal, axis=1)))
        assert new.hal_in.tobytes() == ref.hal_in.tobytes(), f"step {new.steps}"
    _same_state(new, ref)
    assert aligned > 0


def test_cell_index_queries_equal_scans() -> None:
    rng = np.random.default_rng(3)
    for n in (1, 5, 300):
        pos = rng.uniform(-2.0, 30.0, (n, 2))
        pos[: n // 3] = np.round(pos[: n // 3])  # on cell boundaries too
        box = rng.random(n) < 0.5
        alive = rng.random(n) < 0.9
        idx = CellIndex(pos)
        for _ in range(200):
            c = rng.uniform(-4.0, 32.0, 2) if rng.random() < 0.7 else pos[rng.integers(n)] + rng.normal(0, 0.004, 2)
            half = float(rng.choice([ALIGN_TOL, NEAR, 3.0]))
            got = idx.in_box(c - half, c + half)
            want = np.nonzero(np.all(np.abs(pos - c) <= half, axis=1))[0]
            assert set(want.tolist()) <= set(got.tolist()) and np.all(np.diff(got) > 0)
            i = int(rng.integers(n))
            scan = np.nonzero(box & alive & (np.abs(pos - c).max(axis=1) < ALIGN_TOL))[0]
            scan = scan[scan != i]
            assert align_target(idx, pos, box, alive, i, c) == (int(scan[0]) if len(scan) else -1)
            as_box = bool(rng.random() < 0.5)
            assert (footprint_clear(pos, box, 30.0, i, c, as_box, idx)
                    == footprint_clear(pos, box, 30.0, i, c, as_box))
