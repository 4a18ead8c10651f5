"""The native world (ggc/sim/kinematic/_world.c) gives exactly what the firmware world's Python
methods give: a seeded world run with the native path and one with the Python path (``native``
None) have byte-identical HAL inputs and outputs at every step and the same final state, with
whole-arena radio, with loss, latency and range, and in a crowded arena with modules killed;
and its invariant checks find what the Python ones find."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ggc.sim.kinematic.native_world as nw
from ggc.pipeline import compile_source
from ggc.sim.kinematic.controller import DRIVE_GOTO, DRIVE_LEAVE, Config, Controller, load_controller
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.swarm import SwarmWorld
from tests.conftest import GRAMMARS
from tests.sim.kinematic.firmware import firmware_files

#: Frequent broadcasts (ASA every 2 s, seed claims every 0.2 s), so that radio traffic is heavy.
CONFIG = Config(msi=2.0, claim_period=0.2)


@pytest.fixture(scope="module")
def hexapod(tmp_path_factory) -> Controller:
    folder = tmp_path_factory.mktemp("fw")
    rs = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset
    for name, text in firmware_files(rs, "hexapod.gg").items():
        (folder / name).write_text(text, encoding="utf-8")
    return load_controller(folder)


class Seen:
    """What a run exercised, so that a test cannot pass on a run that did nothing."""

    def __init__(self) -> None:
        self.goto_phases: set[int] = set()
        self.leaves = self.bounced = self.failed = 0


def _same_state(a: SwarmWorld, b: SwarmWorld) -> None:
    for name in ("pos", "th", "box", "alive", "link", "made", "state", "ledger", "mode", "distance",
                 "d_mode", "d_status", "d_goal", "d_o", "d_phase", "d_blocked", "d_stuck", "d_slid",
                 "d_reach", "d_from", "d_dir", "d_port", "bounced", "modules"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.sent, a.lost, a.delivered, a.dropped) == (b.sent, b.lost, b.delivered, b.dropped)
    assert dict(a.applied) == dict(b.applied)
    assert a.structures() == b.structures()


def _run_both(ctl: Controller, n: int, params: KinematicParams, seed: int, steps: int,
              kills: dict[int, int] | None = None, **kw: object) -> tuple[SwarmWorld, Seen]:
    native = SwarmWorld(ctl, n, params, seed, CONFIG, **kw)  # type: ignore[arg-type]
    python = SwarmWorld(ctl, n, params, seed, CONFIG, **kw)  # type: ignore[arg-type]
    assert native.native is not None
    python.native = None
    seen = Seen()
    for _ in range(steps):
        for w in (native, python):
            if kills and w.steps in kills:
                w.kill(kills[w.steps])
            w.step()
        assert native.hal_in.tobytes() == python.hal_in.tobytes(), f"step {native.steps}"
        assert native.hal_out.tobytes() == python.hal_out.tobytes(), f"step {native.steps}"
        go = python.d_mode == DRIVE_GOTO
        seen.goto_phases |= set(python.d_phase[go].tolist())
        seen.leaves += int(np.count_nonzero(python.d_mode == DRIVE_LEAVE))
        seen.bounced += int(np.count_nonzero(python.bounced))
        seen.failed += int(np.count_nonzero(python.d_status == 2))
    _same_state(native, python)
    return python, seen


@pytest.mark.parametrize("kw", [{}, {"loss": 0.1, "latency": 0.2, "radio_range": 6.0}],
                         ids=["whole-arena radio", "loss, latency and range"])
def test_the_native_world_is_byte_identical_to_the_python_one(hexapod, kw) -> None:
    w, seen = _run_both(hexapod, 120, KinematicParams(arena=24.0), 5, 500, **kw)
    assert w.largest() >= 3 and seen.goto_phases == {0, 1, 2} and seen.leaves and seen.bounced


def test_crowded_arena_with_kills(hexapod) -> None:
    """Dense (many rejected moves, squares sliding clear) and modules dying mid-run."""
    w, seen = _run_both(hexapod, 80, KinematicParams(arena=16.0), 9, 400,
                        kills={50: 3, 120: 40, 200: 77})
    assert seen.bounced > 100 and seen.goto_phases == {0, 1, 2} and not w.alive[[3, 40, 77]].any()


def test_no_compiler_is_a_clear_error(hexapod, monkeypatch) -> None:
    monkeypatch.setattr(nw, "_compiler", lambda: None)
    monkeypatch.setattr(nw, "_LOADED", {})
    with pytest.raises(nw.NativeWorldError, match="no C compiler"):
        SwarmWorld(hexapod, 10, KinematicParams(), 1)


def test_the_python_path_on_request(hexapod, monkeypatch) -> None:
    monkeypatch.setenv("GGC_SIM_PYTHON", "1")
    assert SwarmWorld(hexapod, 10, KinematicParams(), 1).native is None


@pytest.mark.parametrize("occlusion", [False, True])
def test_camera_occlusion(hexapod, occlusion) -> None:
    """Module 0 looks along +x: 2 is straight ahead, 3 right behind 2 (hidden with occlusion),
    1 to the left of the sight lines (visible either way)."""
    params = KinematicParams(arena=12.0, fov=math.pi / 2, occlusion=occlusion)
    w = SwarmWorld(hexapod, 4, params, 1)
    w.pos[:] = [(5.0, 5.0), (6.0, 5.7), (6.5, 5.0), (6.65, 5.0)]
    w.th[:] = 0.0
    w.hal_out["camera"] = [1, 0, 0, 0]
    w._camera()
    seen = w.hal_in["seen"]["id"][0][: w.hal_in["n_seen"][0]].tolist()
    assert seen == ([1, 2] if occlusion else [1, 2, 3])


def test_occlusion_needs_the_native_world(hexapod, monkeypatch) -> None:
    monkeypatch.setenv("GGC_SIM_PYTHON", "1")
    with pytest.raises(ValueError, match="occlusion"):
        SwarmWorld(hexapod, 4, KinematicParams(occlusion=True), 1)


def _breaches(w: SwarmWorld, before: np.ndarray) -> tuple[list[object], list[object]]:
    """What the native world's checks and the Python ones find in ``w`` as it is."""
    found = []
    for native in (w.native, None):
        keep, w.native = w.native, native
        w.violations = []
        w._check_world(before)
        found.append(list(w.violations))
        w.native = keep
    return found[0], found[1]


def test_the_native_checks_find_what_the_python_ones_find(hexapod) -> None:
    """Each invariant broken on purpose in a seeded world with latched pairs: the native world's
    check (which runs the Python one to name the breaches) reports what the Python one does."""
    w = SwarmWorld(hexapod, 120, KinematicParams(arena=24.0), 5, CONFIG, check="record")
    assert w.native is not None
    before = w.link.copy()
    while not (w.made & (w.link == before)).any():
        before = w.link.copy()
        w.step()
    assert _breaches(w, before) == ([], [])
    i, p = (int(x[0]) for x in np.nonzero(w.made & (w.link == before) & (w.link >= 0)))
    j = int(w.link[i, p])
    q = int(np.nonzero(w.link[j] == i)[0][0])
    free = np.nonzero((w.link < 0).all(axis=1) & ~w.box)[0]
    a, b = int(free[0]), int(free[1])

    def overlap() -> None:
        w.pos[b] = w.pos[a] + 0.3

    def one_sided() -> None:
        w.link[j, q] = -1

    def apart() -> None:
        w.pos[j] += 0.05

    def unmade() -> None:
        w.made[i, p] = False

    def ledger() -> None:
        w.ledger[a] += 1

    for corrupt in (overlap, one_sided, apart, unmade, ledger):
        saved = {name: getattr(w, name).copy() for name in ("pos", "link", "made", "ledger")}
        corrupt()
        native, python = _breaches(w, before)
        assert native == python and native, corrupt.__name__
        for name, arr in saved.items():
            getattr(w, name)[...] = arr
    assert _breaches(w, before) == ([], [])


def test_a_wired_message_on_a_one_sided_latch_fails_as_in_python(hexapod) -> None:
    """The native outbox hands a latch with no way back to the Python method, which fails on it
    (the checks report the latch itself)."""
    for native in (True, False):
        w = SwarmWorld(hexapod, 4, KinematicParams(arena=12.0), 1, CONFIG)
        if not native:
            w.native = None
        w.link[0, 1] = 2  # 2 has no port back to 0
        w.hal_out["n_out"][0] = 1
        w.hal_out["outbox"][0, 0]["port"] = 1
        with pytest.raises(IndexError):
            w._post_messages()


def test_the_native_overlap_check_finds_every_overlap(hexapod) -> None:
    """Random poses (discs and squares, some dead): the native world reports a broken world
    exactly where collision.overlapping_pairs finds a pair (pairs across the borders of the
    grid's cells in every direction)."""
    from ggc.sim.kinematic.collision import overlapping_pairs

    w = SwarmWorld(hexapod, 60, KinematicParams(arena=16.0), 3, CONFIG)
    assert w.native is not None
    rng = np.random.default_rng(7)
    found = {True: 0, False: 0}
    for _ in range(400):
        # a jittered lattice 2 units apart: near neighbours overlap now and then
        lattice = 1.0 + 2.0 * np.stack(np.divmod(rng.permutation(64)[:60], 8), axis=1)
        w.pos[:] = lattice + rng.uniform(-1.0, 1.0, (60, 2)) * rng.choice([0.2, 0.35, 0.5])
        w.box[:] = rng.random(60) < 0.5
        w.alive[:] = rng.random(60) < 0.9
        live = np.nonzero(w.alive)[0]
        expect = bool(overlapping_pairs(w.pos[live], w.box[live]))
        assert w.native.broken(w, w.link.copy()) == expect
        found[expect] += 1
    assert min(found.values()) > 20


def test_snake20_corridor_line_ups_are_byte_identical(tmp_path) -> None:
    """snake20's compact layout has docking cells at the end of corridors one module wide
    (seed 3 lines up along a bent corridor first at step 3008): the corridor line-ups, the
    grown plan windows and the slides leg by leg are the same in both worlds."""
    rs = compile_source(str(GRAMMARS / "snakes.gg"), "snake20").ruleset
    for name, text in firmware_files(rs, "snakes.gg").items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    ctl = load_controller(tmp_path)
    native = SwarmWorld(ctl, 20, KinematicParams(), 3, Config())
    python = SwarmWorld(ctl, 20, KinematicParams(), 3, Config())
    python.native = None
    legs: set[int] = set()
    for _ in range(3400):
        native.step()
        python.step()
        assert native.hal_in.tobytes() == python.hal_in.tobytes(), f"step {native.steps}"
        assert native.hal_out.tobytes() == python.hal_out.tobytes(), f"step {native.steps}"
        legs |= set(python.d_leg[(python.d_mode == DRIVE_GOTO) & (python.d_phase == 2)].tolist())
    _same_state(native, python)
    for name in ("d_bends", "d_leg", "d_bend_dir", "d_bend_len"):
        assert np.array_equal(getattr(native, name), getattr(python, name)), name
    assert legs >= {0, 1}  # a slide along a bent corridor, leg by leg
