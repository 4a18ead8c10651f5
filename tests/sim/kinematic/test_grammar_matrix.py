"""Every grammar in grammars/ from ``.gg`` to assembled robot under each condition the issue
names: ``ggc firmware`` → the strict compile → the firmware world (invariants checked every
step) → exactly |V| modules in one complete structure, with 10% radio loss and ASA, without
ASA, and with 10% loss without ASA. One seed of the first in the default tier (about 15 s of
CPU for all grammars); the rest, two seeds each, in the slow tier."""

from __future__ import annotations

from pathlib import Path

import pytest

from ggc.sim.kinematic.controller import Controller
from tests.conftest import GRAMMARS
from tests.sim.kinematic.test_firmware_e2e import assemble, assert_assembled, build

#: (file, target, |V|): the grammars whose firmware builds with free modules only.
GRAMMAR_CASES = [("comb", None, 18), ("deeptree", None, 16), ("star", None, 9), ("snakes", "snake10", 10),
                 ("hexapod", None, 23)]
#: Long enough for the slowest case measured (hexapod, 10% loss, no ASA, seed 2: 3,821 s).
LIMIT = 7200.0

_BUILT: dict[tuple[str, str | None], tuple[Controller, int]] = {}


def _controller(grammar: str, target: str | None, tmp_path_factory: pytest.TempPathFactory) -> tuple[Controller, int]:
    key = (grammar, target)
    if key not in _BUILT:
        _BUILT[key] = build(GRAMMARS / f"{grammar}.gg", Path(tmp_path_factory.mktemp(grammar)), target)
    return _BUILT[key]


@pytest.mark.parametrize(("grammar", "target", "size"), GRAMMAR_CASES)
def test_every_grammar_assembles_with_loss_and_asa(grammar, target, size, tmp_path_factory):
    ctl, n = _controller(grammar, target, tmp_path_factory)
    assert n == size
    assert_assembled(assemble(ctl, n, 1, loss=0.1, msi=60.0, limit=LIMIT), n)


@pytest.mark.slow
@pytest.mark.parametrize(("loss", "msi", "seeds"), [(0.1, 60.0, (2,)), (0.0, None, (1, 2)), (0.1, None, (1, 2))],
                         ids=["loss-asa", "plain", "loss"])
@pytest.mark.parametrize(("grammar", "target", "size"), GRAMMAR_CASES)
def test_every_grammar_assembles_in_every_condition(grammar, target, size, loss, msi, seeds, tmp_path_factory):
    ctl, n = _controller(grammar, target, tmp_path_factory)
    for seed in seeds:
        assert_assembled(assemble(ctl, n, seed, loss=loss, msi=msi, limit=LIMIT), n)
