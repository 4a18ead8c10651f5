"""Joins of two structures in the firmware world (docs/firmware.md, "Joining two structures"):
a module killed while its structure is carried leaves no inconsistent pair and no join applied,
and a pilot whose partner vanished releases its structure and tries again later; the Python world
refuses joins, naming the engine that carries them out."""

from __future__ import annotations

import numpy as np
import pytest

from ggc.commands.main import main
from ggc.sim.kinematic.controller import DRIVE_CARRY, Config
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.swarm import _STEP, SwarmWorld
from tests.conftest import GRAMMARS
from tests.sim.kinematic.test_firmware_e2e import LIMIT, build

HOLD = 15  # GGC_MSG_HOLD


@pytest.fixture(scope="module")
def klavins(tmp_path_factory):  # type: ignore[no-untyped-def]
    return build(GRAMMARS / "klavins.gg", tmp_path_factory.mktemp("klavins"))


def carrying(w: SwarmWorld, steps: int) -> int:
    """Step ``w`` until a pilot has carried its structure ``steps`` steps; the pilot."""
    run = 0
    while w.time < LIMIT:
        w.step()
        run = run + 1 if w.carries else 0
        if run >= steps:
            return next(iter(w.carries))
    raise AssertionError("no structure was carried")


@pytest.mark.parametrize("victim", ["pilot", "member", "partner"])
def test_a_module_killed_while_its_structure_moves_leaves_no_inconsistent_pair(klavins, victim):  # type: ignore[no-untyped-def]
    ctl, _ = klavins
    w = SwarmWorld(ctl, 4, KinematicParams(), 1, Config(), check="raise")
    pilot = carrying(w, 5)
    c = w.carries[pilot]
    members = w._members(pilot).tolist()
    assert len(members) == 2
    if victim == "pilot":
        k = pilot
    elif victim == "member":
        k = next(m for m in members if m != pilot)
    else:
        face = np.array(c.goal) + _STEP[(c.port + c.o) % 4]
        k = int(np.argmin(np.abs(w.pos - face).max(axis=1)))
        assert k not in members and float(np.abs(w.pos[k] - face).max()) < 0.01
    before = dict(w.applied)
    w.kill(k)
    # The invariants are checked at every step ("raise"): no rule on one side only, every
    # latched pair's states an edge of the rule set, no overlap while the structure moves.
    while pilot in w.carries or w.hal_out["drive"][pilot] == DRIVE_CARRY and w.alive[pilot]:
        assert w.time < LIMIT
        w.step()
    # The pilot gave up (the partner vanished, or its own structure changed under it): no join.
    assert w.applied.get(3, 0) == before.get(3, 0) and w.violations == []
    if victim == "partner":
        holds = 0
        for _ in range(2000):
            w.step()
            out = w.hal_out[pilot]
            holds += sum(1 for m in out["outbox"][:out["n_out"]] if m["type"] == HOLD)
        assert holds > 0  # its pair was released, and its pilot tries again later


def test_the_python_world_refuses_a_join_and_names_the_engine_that_carries_it_out(capsys):  # type: ignore[no-untyped-def]
    args = ["simulate", str(GRAMMARS / "klavins.gg"), "--max-time", "10"]
    assert main([*args, "--engine", "kinematic-reference"]) == 1
    err = capsys.readouterr().err
    assert "[unsupported-rule]" in err and "engine kinematic (the firmware world) carries joins out" in err
    assert "Traceback" not in err


def test_the_native_and_the_python_world_carry_a_structure_alike(klavins):  # type: ignore[no-untyped-def]
    """Structures are moved by Python code in both paths of the world: a join run stays
    byte-identical between them, step by step."""
    ctl, n = klavins
    native = SwarmWorld(ctl, n, KinematicParams(), 2, Config(), loss=0.1)
    python = SwarmWorld(ctl, n, KinematicParams(), 2, Config(), loss=0.1)
    assert native.native is not None
    python.native = None
    carried = 0
    while not native.completed:
        assert native.time < LIMIT
        native.step()
        python.step()
        carried += bool(native.carries)
        assert native.hal_in.tobytes() == python.hal_in.tobytes()
        assert native.hal_out.tobytes() == python.hal_out.tobytes()
        for name in ("pos", "th", "box", "link", "d_status", "distance"):
            assert np.array_equal(getattr(native, name), getattr(python, name)), name
    assert python.completed and carried > 10 and native.applied[3] == 1


def test_a_member_killed_as_the_join_closes_leaves_it_applied_on_both_sides(klavins):  # type: ignore[no-untyped-def]
    """The pilot sees its join's connector closed and a latch of its own gone in the same step:
    the join is applied (the partner applies it in that step too), then nothing more."""
    ctl, _ = klavins
    w = SwarmWorld(ctl, 4, KinematicParams(), 1, Config(), check="raise")
    pilot = carrying(w, 1)
    member = next(m for m in w._members(pilot).tolist() if m != pilot)
    while not (w.hal_out["latch"][pilot] and (w.link[pilot] >= 0).sum() == 2):
        assert w.time < LIMIT
        w.step()
    w.kill(member)                            # between the latch closing and both applying it
    w.step()
    assert w.applied[3] == 1 and w.completed and w.violations == []
    assert w.state[pilot] == w.ledger[pilot] == 3
