"""The kinematic world as a whole: invariants checked every step, ASA, determinism, completion,
rule sets it refuses. The Python world (engine ``kinematic-reference``) throughout; determinism
and worker processes also for the firmware world (engine ``kinematic``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ggc.emit import sim_results
from ggc.sim.engine import ASAParams, SimParams, get_engine
from ggc.sim.kinematic import KinematicParams, World, run_world
from ggc.sim.kinematic.state import DOCKED, LEAVE
from ggc.sim.results import RunSpec
from tests.sim.helpers import grammar


@pytest.fixture(autouse=True)
def _firmware() -> None:
    from ggc.experiments.firmware import install

    install()


#: Detaching made frequent, so that short runs exercise reversals as well as docking.
BUSY = KinematicParams(detach_rate=0.05)


def _checked_run(name: str, n: int, seed: int, max_time: float, kp: KinematicParams,
                 asa: ASAParams | None = None) -> tuple[World, list[str], dict[str, int]]:
    errors: list[str] = []
    seen = {"docked_steps": 0, "leaving_steps": 0, "max_n": 0}

    def check(w: World) -> None:
        errs = w.check_invariants()
        if errs and not errors:
            errors.extend(f"t={w.time:.1f}: {e}" for e in errs[:5])
        seen["docked_steps"] += int(np.any(w.beh == DOCKED))
        seen["leaving_steps"] += int(np.any(w.beh == LEAVE))
        seen["max_n"] = max(seen["max_n"], int(w.n))

    _, w = run_world(grammar(name), n, SimParams(max_time=max_time, asa=asa), seed, kp, on_step=check)
    return w, errors, seen


def test_invariants_hold_every_step_snake5() -> None:
    w, errors, seen = _checked_run("snake5", 8, 3, 900.0, BUSY)
    assert errors == []
    # The run exercised what the invariants are about.
    assert w.dockings >= 3 and w.applied.sum() > w.dockings
    assert seen["docked_steps"] > 0 and seen["leaving_steps"] > 0


def test_invariants_hold_every_step_hexapod_with_asa() -> None:
    w, errors, _ = _checked_run("hexapod", 23, 2, 400.0, BUSY, ASAParams(msi=30, mpp=1.0, psplit=0.5))
    assert errors == []
    assert w.dockings >= 5 and w.messages_sent > 0


def test_invariant_checker_can_fail() -> None:
    w, errors, _ = _checked_run("snake5", 8, 3, 300.0, KinematicParams())
    assert errors == [] and w.structures
    s = next(iter(w.structures.values()))
    a, b = sorted(next(iter(s.edges)))
    keep = w.pos[b].copy()
    # Two modules on top of each other overlap.
    w.pos[b] = w.pos[a] + 0.2
    assert any("overlap" in e for e in w.check_invariants())
    w.pos[b] = keep
    assert w.check_invariants() == []
    # A docked module nudged off its cell breaks the geometry.
    w.pos[b] += 0.3
    errs = w.check_invariants()
    assert any("embedding" in e or "adjacent" in e for e in errs)
    w.pos[b] = keep
    # A module that vanished from its structure breaks the count.
    s.members.remove(b)
    assert any("count" in e for e in w.check_invariants())


def _doc(name: str, n: int, seed: int, max_time: float, asa: ASAParams | None = None,
         engine: str = "kinematic-reference") -> str:
    spec = RunSpec(grammar(name), engine, n, SimParams(max_time=max_time, asa=asa), seed, 1)
    res = [get_engine(engine).run(spec.ruleset, n, spec.params, seed)]
    return sim_results.convert(spec, res, source=name)


@pytest.mark.parametrize("engine", ["kinematic-reference", "kinematic"])
def test_same_seed_same_results_file(engine: str) -> None:
    a = _doc("snake5", 8, 5, 300.0, engine=engine)
    assert a == _doc("snake5", 8, 5, 300.0, engine=engine)
    assert a != _doc("snake5", 8, 6, 300.0, engine=engine)
    t = json.loads(a)["trials"][0]
    assert t["kinematic"]["distance"] > 0 and t["steps"] == round(t["end_time"] / 0.1)


def test_mpp_zero_is_plain_rsgp() -> None:
    rs = grammar("snake5")
    plain, _ = run_world(rs, 8, SimParams(max_time=600.0), 7)
    silent, _ = run_world(rs, 8, SimParams(max_time=600.0, asa=ASAParams(msi=20, mpp=0.0)), 7)
    loud, _ = run_world(rs, 8, SimParams(max_time=600.0, asa=ASAParams(msi=20, mpp=1.0, psplit=1.0)), 7)
    assert silent.messages_sent > 0 and silent.messages_received == 0
    assert silent.series == plain.series and silent.applications == plain.applications
    assert silent.distance == plain.distance and silent.time == plain.time
    # ... while messages that arrive change the run (so the comparison can fail).
    assert loud.messages_received > 0 and (loud.series != plain.series or loud.distance != plain.distance)


def test_snake5_completes_with_five_modules() -> None:
    res, w = run_world(grammar("snake5"), 5, SimParams(max_time=1800.0), SNAKE_SEED, OURS)
    assert res.completed and res.time is not None and res.time <= 1800.0
    assert max(res.series.largest) == 5 and w.check_invariants() == []
    s = w.structures[w.complete_sid]
    assert len(s.members) == 5


#: Fixed seeds that complete (found once; a change of the engine may need new ones). They use
#: our own embedding, so that a change in ggc.layout's solutions does not move them.
SNAKE_SEED = 3
HEXAPOD_SEED = 1
OURS = KinematicParams(embedding="backtracking")


def test_hexapod_completes_with_23_modules() -> None:
    # With ASA (MSI 60 s); without it, see test_hexapod_completes_with_23_modules_without_asa.
    res, w = run_world(grammar("hexapod"), 23, SimParams(max_time=7200.0, asa=ASAParams(msi=60)),
                       HEXAPOD_SEED, OURS)
    assert res.completed and max(res.series.largest) == 23
    assert w.check_invariants() == []


def test_rules_without_provenance_or_joining_structures_are_refused() -> None:
    from ggc.diagnostics import GgcError
    from ggc.rules.ir import Provenance, Rule, RuleKind, RuleSet, Step, Target
    from tests.sim.helpers import hand_ruleset

    bare = hand_ruleset([("a", "b")], [("construct", ("A", "A"), ("x", "y"), 1, None)])
    with pytest.raises(GgcError, match="target edge"):
        World(bare, 4, KinematicParams(), 1)
    t = Target("t3", ("a", "b", "c"), (("a", "b"), ("b", "c")))
    joins = RuleSet(t, (
        Rule(1, RuleKind.CONSTRUCT, ("A", "A"), ("x", "y"), 1, provenance=Provenance(Step.CONSTRUCT, ("a", "b"))),
        Rule(2, RuleKind.CONSTRUCT, ("y", "x"), ("p", "q"), 1, irreversible=True,
             provenance=Provenance(Step.CONSTRUCT, ("b", "c")))))
    with pytest.raises(GgcError, match="joins two structures"):
        World(joins, 4, KinematicParams(), 1)


def test_recording_ends_with_the_completed_target() -> None:
    from ggc.sim.kinematic.animation import record_trial

    res, rec = record_trial(grammar("snake5"), 5, SimParams(max_time=1800.0), SNAKE_SEED, cap=16, kparams=OURS,
                            engine="kinematic-reference")
    assert res.completed and len(rec.frames) <= 17
    assert rec.times[-1] == pytest.approx(res.end_time)
    assert len(rec.edges[-1]) == 2 * 4  # the four edges of the snake
    assert rec.leds == []


def test_a_recording_of_the_firmware_world_has_its_leds_and_latches() -> None:
    from ggc.sim.kinematic.animation import record_trial
    from ggc.sim.kinematic.engine import firmware_controller

    rs = grammar("snake5")
    res, rec = record_trial(rs, 5, SimParams(max_time=1800.0), 1, cap=16)
    assert res.completed and len(rec.frames) == len(rec.leds) <= 17
    assert rec.times[-1] == pytest.approx(res.end_time)
    # The completed snake: four latches, every module in the one structure's colour, and lit
    # with the LED colour of a state of firmware.json's (none the free modules' white).
    last = rec.frames[-1]
    assert len(rec.edges[-1]) == 2 * 4 and len({last[4 * i + 3] for i in range(5)}) == 1 and last[3] >= 5
    tables = firmware_controller(rs).controller.tables
    leds = {int(st["led"][1:], 16) for st in tables["states"] if st["code"] != tables["free_state"]}
    assert set(rec.leds[-1]) <= leds


@pytest.mark.parametrize("engine", ["kinematic-reference", "kinematic"])
def test_worker_processes_give_the_same_trials(engine: str) -> None:
    from ggc.sim.results import run_trials

    spec = RunSpec(grammar("snake5"), engine, 6, SimParams(max_time=200.0), 11, 2)
    one = [r.to_json() for r in run_trials(spec, 1)]
    assert one == [r.to_json() for r in run_trials(spec, 2)]
    assert one[0] != one[1]


#: The hexapod without ASA (the issue's "done when" run): a fixed seed that completes with
#: our embedding within the default time limit.
HEXAPOD_PLAIN_SEED = 1


def test_hexapod_completes_with_23_modules_without_asa() -> None:
    from ggc.sim.kinematic import DEFAULT_MAX_SECONDS

    res, w = run_world(grammar("hexapod"), 23, SimParams(), HEXAPOD_PLAIN_SEED, OURS)
    assert res.completed and res.time is not None and res.time <= DEFAULT_MAX_SECONDS
    assert max(res.series.largest) == 23 and len(w.structures[w.complete_sid].members) == 23
    assert w.check_invariants() == []


@pytest.mark.slow
def test_hexapod_without_asa_completes_for_most_seeds() -> None:
    # Seeds 1-8 (docs/kinematic.md: 7/8 within the default limit of 3600 s; without the seed
    # room, 0/8).
    done = [run_world(grammar("hexapod"), 23, SimParams(), seed, OURS)[0].completed for seed in range(1, 9)]
    assert sum(done) >= 6
