"""snake20 from ``.gg`` to assembled robot in the firmware world (slow tier). ``ggc firmware``'s
compact layout folds the snake into a 4 x 5 box whose last eight cells lie at the ends of
corridors one module wide (and round a bend of one): the joiners line up along the corridor,
and squares caught in the pocket slide out of it. Invariants are checked every step."""

from __future__ import annotations

import pytest

from ggc.sim.kinematic.controller import Controller
from tests.conftest import GRAMMARS
from tests.sim.kinematic.test_firmware_e2e import assemble, assert_assembled, build

#: s of simulated time: ASA's seed 3 completes at 4075.5 s, beyond the default 3600 s.
LIMIT = 5400.0


@pytest.fixture(scope="module")
def snake20(tmp_path_factory) -> tuple[Controller, int]:
    return build(GRAMMARS / "snakes.gg", tmp_path_factory.mktemp("snake20"), "snake20")


@pytest.mark.slow
@pytest.mark.parametrize("msi", [None, 60.0], ids=["without ASA", "with ASA"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_snake20_assembles(snake20, seed, msi) -> None:
    ctl, n = snake20
    assert n == 20
    assert_assembled(assemble(ctl, n, seed, msi=msi, limit=LIMIT), n)
