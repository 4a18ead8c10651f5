"""The compiled controller through its ctypes glue: the HAL structs agree with C, the build is
cached, and the construction handshake commits exactly when the connector closes."""

from __future__ import annotations

import numpy as np
import pytest

from ggc.commands.main import main
from ggc.pipeline import compile_source
from ggc.sim.kinematic.controller import (
    DRIVE_HOLD,
    HAL_IN,
    HAL_OUT,
    RADIO,
    Config,
    Controller,
    load_controller,
)
from tests.conftest import GRAMMARS
from tests.sim.kinematic.firmware import firmware_files

DOCK_REQ, DOCK_OFFER = 2, 3
STATIONARY, DOCKED = 1, 3


@pytest.fixture(scope="module")
def snake(tmp_path_factory) -> Controller:
    folder = tmp_path_factory.mktemp("fw")
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    for name, text in firmware_files(rs, "snake5.gg").items():
        (folder / name).write_text(text, encoding="utf-8")
    return load_controller(folder)


def request_payload(who: int, seq: int, state: int = 0, hops: int = 0) -> list[int]:
    """A DOCK_REQ's payload (docs/firmware.md): requester id (32 bits), sequence, state (16
    bits each), hops (8 bits), little-endian."""
    return [*who.to_bytes(4, "little"), *seq.to_bytes(2, "little"), *state.to_bytes(2, "little"), hops]


def _stationary_module(ctl: Controller) -> tuple[np.ndarray, int]:
    """A module that starts stationary (ggc_init draws wander or stationary), stepped once."""
    for seed in range(1, 50):
        mods = np.zeros(ctl.module_size, dtype=np.uint8)
        ctl.init(mods, np.array([seed], dtype=np.uint32), Config(claim_period=None))
        hin, hout = np.zeros(1, HAL_IN), np.zeros(1, HAL_OUT)
        hin["now"] = 100
        ctl.step_all(mods, hin, hout)
        if hout["mode"][0] == STATIONARY:
            return mods, seed
    raise AssertionError("no seed starts stationary")


def test_layout_and_cache(snake, tmp_path):
    assert snake.module_size > 0 and HAL_IN.itemsize == 292 and HAL_OUT.itemsize == 252
    # The build is keyed by the files' contents: a copy elsewhere is the same library.
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    for name, text in firmware_files(rs, "snake5.gg").items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    assert load_controller(tmp_path) is snake


def test_seed_handshake_commits_when_the_connector_closes(snake):
    mods, _ = _stationary_module(snake)
    hin, hout = np.zeros(1, HAL_IN), np.zeros(1, HAL_OUT)
    hin["now"] = 200
    hin["x"], hin["y"] = 5000, 5000
    hin["n_in"] = 1
    req = hin["inbox"][0, 0]
    req["src"], req["dst"], req["port"], req["type"] = 9, 0, RADIO, DOCK_REQ
    req["data"][:9] = request_payload(9, 1)
    hin["inbox"][0, 0] = req
    snake.step_all(mods, hin, hout)
    out = hout[0]
    offers = [m for m in out["outbox"][:out["n_out"]] if m["type"] == DOCK_OFFER]
    assert len(offers) == 1 and offers[0]["dst"] == 9 and offers[0]["port"] == RADIO
    assert out["drive_new"] == 1 and out["drive"] == DRIVE_HOLD
    armed = int(out["arm"])
    assert bin(armed).count("1") == 1 and out["applied_rule"] == 0
    port = armed.bit_length() - 1
    # Another step without the latch: still armed, nothing applied.
    hin["n_in"] = 0
    hin["now"] = 300
    snake.step_all(mods, hin, hout)
    assert hout["arm"][0] == armed and hout["applied_rule"][0] == 0 and hout["state"][0] == 0
    # The connector closed with consent: the seed rule is applied on this side now.
    hin["now"] = 400
    hin["latched"] = armed
    snake.step_all(mods, hin, hout)
    assert hout["applied_rule"][0] == 1 and hout["applied_port"][0] == port
    assert hout["state"][0] != 0 and hout["mode"][0] == DOCKED and hout["arm"][0] == 0


def test_unagreed_latch_is_opened_and_nothing_applied(snake):
    mods, _ = _stationary_module(snake)
    hin, hout = np.zeros(1, HAL_IN), np.zeros(1, HAL_OUT)
    hin["now"] = 200
    hin["latched"] = 0b0100
    snake.step_all(mods, hin, hout)
    assert hout["unlatch"][0] == 0b0100 and hout["applied_rule"][0] == 0 and hout["state"][0] == 0


def _ask(ctl: Controller, mods: np.ndarray, now: int, who: int, seq: int) -> list:
    """A DOCK_REQ from ``who`` (free state, sequence ``seq``) at ``now``: the offers it gets."""
    hin, hout = np.zeros(1, HAL_IN), np.zeros(1, HAL_OUT)
    hin["now"] = now
    hin["x"], hin["y"] = 5000, 5000
    hin["n_in"] = 1
    req = hin["inbox"][0, 0]
    req["src"], req["dst"], req["port"], req["type"] = who, 0, RADIO, DOCK_REQ
    req["data"][:9] = request_payload(who, seq)
    hin["inbox"][0, 0] = req
    ctl.step_all(mods, hin, hout)
    out = hout[0]
    return [m.copy() for m in out["outbox"][:out["n_out"]] if m["type"] == DOCK_OFFER]


def test_a_lost_offer_is_offered_again_to_the_same_requester_only(snake):
    mods, _ = _stationary_module(snake)
    first = _ask(snake, mods, 200, 9, 1)
    assert len(first) == 1
    assert _ask(snake, mods, 2300, 10, 1) == []  # reserved for 9: another requester gets nothing
    again = _ask(snake, mods, 2400, 9, 2)  # 9 asks again: its offer was lost
    assert len(again) == 1 and again[0]["dst"] == 9
    assert bytes(again[0]["data"]) == bytes(first[0]["data"])  # the same port, pose and rule


HOLD, HELD, RELEASE, PROPOSE, ACCEPT, REFUSE = 15, 16, 17, 5, 6, 7


@pytest.fixture(scope="module")
def klavins(tmp_path_factory) -> Controller:
    folder = tmp_path_factory.mktemp("fw-klavins")
    # The command's rule set: the grammar written by hand (compile_source builds the target's).
    assert main(["firmware", str(GRAMMARS / "klavins.gg"), "-o", str(folder), "-q"]) == 0
    return load_controller(folder)


class One:
    """One module stepped by hand: its inbox for the next step, its outbox after it."""

    def __init__(self, ctl: Controller, mods: np.ndarray) -> None:
        self.ctl, self.mods = ctl, mods
        self.hin, self.hout = np.zeros(1, HAL_IN), np.zeros(1, HAL_OUT)
        self.hin["x"], self.hin["y"] = 5000, 5000
        #: What the step that docked it sent (:func:`_docked`).
        self.sent: list = []

    def step(self, now: int, *msgs: tuple[int, int, list[int]]) -> list:
        """Step at ``now`` with messages (type, port, payload) from module 9; what it sent."""
        self.hin["now"] = now
        self.hin["n_in"] = len(msgs)
        for k, (kind, port, data) in enumerate(msgs):
            m = self.hin["inbox"][0, k]
            m["src"], m["dst"], m["port"], m["type"] = 9, 0, port, kind
            m["data"][:] = 0
            m["data"][:len(data)] = data
            self.hin["inbox"][0, k] = m
        self.ctl.step_all(self.mods, self.hin, self.hout)
        out = self.hout[0]
        return [m.copy() for m in out["outbox"][:out["n_out"]]]


def _docked(ctl: Controller, state: int) -> tuple[One, int]:
    """A module docked by the seed rule (a free module 9 latched at its armed port) in
    ``state``, and that port; ``sent`` holds what it sent at the step it docked."""
    for seed in range(1, 200):
        mods = np.zeros(ctl.module_size, dtype=np.uint8)
        ctl.init(mods, np.array([seed], dtype=np.uint32), Config(claim_period=None))
        one = One(ctl, mods)
        one.step(100)
        if one.hout["mode"][0] != STATIONARY:
            continue
        one.step(200, (DOCK_REQ, RADIO, request_payload(9, 1)))
        port = int(one.hout["arm"][0]).bit_length() - 1
        one.hin["latched"] = 1 << port
        one.sent = one.step(300)
        assert one.hout["applied_rule"][0] == 1
        if one.hout["state"][0] == state:
            return one, port
    raise AssertionError(f"no seed docks in state {state}")


def test_a_held_member_takes_part_in_no_handshake_until_released(klavins):
    one, port = _docked(klavins, 1)            # p: no join of its own
    pilot = (9).to_bytes(4, "little")
    sent = one.step(400, (HOLD, port, list(pilot)))
    held = [m for m in sent if m["type"] == HELD]
    # Nothing beyond it: it answers HELD ok towards the pilot at once.
    assert len(held) == 1 and held[0]["port"] == port and list(held[0]["data"][:5]) == [*pilot, 1]
    destroy = [2, 0, 2, 0, 1]                  # PROPOSE r2 (p - q => A A), my state q, my role 1
    assert [m["type"] for m in one.step(500, (PROPOSE, port, destroy))] == [REFUSE]
    assert one.step(600, (RELEASE, port, list(pilot))) == []   # nothing beyond it to tell
    assert [m["type"] for m in one.step(700, (PROPOSE, port, destroy))] == [ACCEPT]


def test_a_docked_module_with_a_join_pilots_its_structure(klavins):
    one, port = _docked(klavins, 2)            # q: the join q q => r - r is its own
    me = [0, 0, 0, 0]  # its id, 0
    hold = [m for m in one.sent if m["type"] == HOLD]
    assert len(hold) == 1 and hold[0]["port"] == port and list(hold[0]["data"][:4]) == me
    # Locked: it asks every module in range for a join's offer, a request no one relays.
    sent = one.step(400, (HELD, port, [*me, 1]))
    req = [m for m in sent if m["type"] == DOCK_REQ]
    assert len(req) == 1 and req[0]["dst"] == 0xFFFFFFFF and req[0]["port"] == RADIO
    assert req[0]["data"][6] == 2 and req[0]["data"][9] == 1
    # The pilot is busy: its pair cannot break up meanwhile.
    assert [m["type"] for m in one.step(500, (PROPOSE, port, [2, 0, 1, 0, 0]))] == [REFUSE]


def test_a_refused_lock_releases_the_structure(klavins):
    one, port = _docked(klavins, 2)
    me = [0, 0, 0, 0]  # its id, 0
    sent = one.step(400, (HELD, port, [*me, 0]))
    assert [m["type"] for m in sent] == [RELEASE] and list(sent[0]["data"][:4]) == me
    # No longer busy: the pair's reversal is accepted.
    assert [m["type"] for m in one.step(500, (PROPOSE, port, [2, 0, 1, 0, 0]))] == [ACCEPT]


@pytest.mark.parametrize("ok", [1, 0])
def test_the_lock_echoes_round_a_cycle_towards_the_pilot(klavins, ok):
    """A member with a second latched port passes HOLD on, answers a HOLD that comes round a
    cycle at once, and answers the pilot only when everything beyond it has (a refusal too)."""
    one, port = _docked(klavins, 1)
    other = (port + 2) % 4
    one.hin["latched"] = (1 << port) | (1 << other)
    one.step(350)
    pilot = list((9).to_bytes(4, "little"))
    sent = one.step(400, (HOLD, port, pilot))
    assert [(m["type"], m["port"]) for m in sent] == [(HOLD, other)]
    sent = one.step(500, (HOLD, other, pilot))       # the same pilot's HOLD, round the cycle
    assert [(m["type"], m["port"], m["data"][4]) for m in sent] == [(HELD, other, 1)]
    sent = one.step(600, (HELD, other, [*pilot, ok]))
    assert [(m["type"], m["port"], m["data"][4]) for m in sent] == [(HELD, port, ok)]
