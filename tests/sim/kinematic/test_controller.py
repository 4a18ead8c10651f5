"""The compiled controller through its ctypes glue: the HAL structs agree with C, the build is
cached, and the construction handshake commits exactly when the connector closes."""

from __future__ import annotations

import numpy as np
import pytest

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
