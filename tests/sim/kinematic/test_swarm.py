"""The kinematic world running the compiled controller: its invariants hold every step (also with
message loss), a module killed mid-handshake leaves no inconsistent pair, and the checker can
fail."""

from __future__ import annotations

import numpy as np
import pytest

from ggc.pipeline import compile_source
from ggc.sim.kinematic.controller import Config, Controller, load_controller
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.swarm import InvariantError, SwarmWorld
from tests.conftest import GRAMMARS
from tests.sim.kinematic.firmware import firmware_files

COMMIT = 8
PARAMS = KinematicParams(arena=12.0)


@pytest.fixture(scope="module")
def snake(tmp_path_factory) -> Controller:
    folder = tmp_path_factory.mktemp("fw")
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    for name, text in firmware_files(rs, "snake5.gg").items():
        (folder / name).write_text(text, encoding="utf-8")
    return load_controller(folder)


def test_invariants_hold_every_step_with_message_loss(snake):
    w = SwarmWorld(snake, 5, PARAMS, 1, Config(), loss=0.1, latency=0.2, check="raise")
    while w.steps < 6000 and sum(w.applied.values()) < 4:
        w.step()
    assert sum(w.applied.values()) >= 4 and w.lost > 0 and w.delivered > 0
    assert w.applied.get(1, 0) >= 1  # the seed rule, on both sides


def _run_until(w: SwarmWorld, found, limit: int) -> int | None:
    while w.steps < limit:
        w.step()
        hit = found(w)
        if hit is not None:
            return int(hit)
    return None


def test_module_killed_between_commit_and_apply_leaves_no_inconsistent_pair(snake):
    w = SwarmWorld(snake, 6, PARAMS, 2, Config(edge_period=0.5, destroy_odds=1.0), check="raise")

    def commit_in_flight(w: SwarmWorld) -> int | None:
        for msgs in w._queue.get(w.steps + 1, []):
            commits = msgs[msgs["type"] == COMMIT]
            if len(commits):
                return int(commits["dst"][0])
        return None

    victim = _run_until(w, commit_in_flight, 6000)
    assert victim is not None, "no rule handshake between docked modules happened"
    partner = int(next(m["src"] for msgs in w._queue[w.steps + 1] for m in msgs if m["type"] == COMMIT))
    before = int(w.state[partner])
    w.kill(victim)
    w.step()  # the initiator sees its latch gone: it does not apply the rule
    assert w.hal_out["applied_rule"][partner] == 0 and int(w.state[partner]) == before
    for _ in range(300):
        w.step()
    assert w.violations == []


def test_module_killed_after_the_latch_closed_applies_nothing_on_the_other_side(snake):
    w = SwarmWorld(snake, 6, PARAMS, 3, Config(), check="raise")
    closed: list[int] = []

    def latch_closed(w: SwarmWorld) -> int | None:
        asked = np.nonzero(w.hal_out["latch"])[0]
        for i in asked.tolist():
            if (w.link[i] >= 0).any() and int(w.ledger[i]) == int(w.state[i]):
                closed.append(i)
                return int(w.link[i][w.link[i] >= 0][0])
        return None

    grower = _run_until(w, latch_closed, 6000)
    assert grower is not None, "no docking happened"
    joiner = closed[0]
    w.kill(grower)
    w.step()
    assert w.hal_out["applied_rule"][joiner] == 0 and int(w.state[joiner]) == 0
    for _ in range(300):
        w.step()
    assert w.violations == []


def test_the_checker_finds_a_one_sided_change(snake):
    w = SwarmWorld(snake, 5, PARAMS, 1, Config(), check="record")
    while w.steps < 4000 and not w.structures():
        w.step()
    assert w.structures() and w.violations == []
    i = w.structures()[0][0]
    w.ledger[i] = 99  # as if the module had changed state without its partner
    w.step()
    assert any("rules applied on both sides" in v.what and v.modules == (i,) for v in w.violations)
    w2 = SwarmWorld(snake, 5, PARAMS, 1, Config(), check="raise")
    w2.pos[1] = w2.pos[0]  # two modules in one place
    with pytest.raises(InvariantError, match="overlap"):
        w2.step()


def _messages(box: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The messages of an inbox or outbox array, flattened, and the module each belongs to."""
    rows = np.repeat(np.arange(len(counts)), counts)
    cols = np.concatenate([np.arange(c) for c in counts.tolist()])
    return box[rows, cols], rows


def test_ids_are_32_bits_wide_in_a_world_of_100000_modules(snake):
    """Ids past 16 bits stay distinct and messages reach the module they are addressed to: a
    wanderer's request goes to the id its camera read, the offer back to the id the request's
    payload carries (the first step starts the drives, the second sends requests, the third
    delivers them and sends the offers)."""
    n = 100_000
    w = SwarmWorld(snake, n, KinematicParams(), 1, Config(), radio_range=5.0, check="off")
    for _ in range(3):
        w.step()
    sent, sender = _messages(w.hal_out["outbox"], w.hal_out["n_out"])
    assert (sent["src"] == sender).all() and sender.max() >= 1 << 16
    got, receiver = _messages(w.hal_in["inbox"], w.hal_in["n_in"])
    requests = got["type"] == 2
    assert requests.any() and (got["dst"] == receiver).all() and receiver[requests].max() >= 1 << 16
    # Every offer answers a request its sender received at this step, addressed to the
    # requester the payload names (32 bits, little-endian).
    asked = {(int(r), int(m["src"])) for r, m in zip(receiver[requests], got[requests])}
    named = {int.from_bytes(bytes(m["data"][:4]), "little") for m in got[requests]}
    assert named == {int(m["src"]) for m in got[requests]}
    offers = sent["type"] == 3
    assert offers.any() and max(sent["dst"][offers]) >= 1 << 16
    assert {(int(s), int(m["dst"])) for s, m in zip(sender[offers], sent[offers])} <= asked
    queued = np.concatenate(w._queue[w.steps + 1])
    assert sorted(queued[queued["type"] == 3]["dst"].tolist()) == sorted(sent["dst"][offers].tolist())
