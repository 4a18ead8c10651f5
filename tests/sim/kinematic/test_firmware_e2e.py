"""From ``.gg`` to assembled robot: ``ggc firmware`` writes the controller, gcc compiles it with
-std=c99 -Wall -Wextra -Werror -pedantic -Wconversion, the kinematic world runs it (invariants
checked every step) and the target assembles with exactly |V| modules — also with 10% radio
loss and with ASA; klavins.gg's join of two structures too. The hexapod, the larger grammars and
random trees are in the slow tier."""

from __future__ import annotations

from pathlib import Path

import pytest
from scipy.stats import mannwhitneyu  # type: ignore[import-untyped]

from ggc.commands.main import main
from ggc.pipeline import compile_source
from ggc.randtree import random_tree, tree_to_gg
from ggc.sim.kinematic.controller import Config, Controller, load_controller
from ggc.sim.kinematic.engine import run_swarm, run_world
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.swarm import SwarmWorld
from ggc.sim.params import SimParams
from tests.conftest import GRAMMARS
from tests.emit.cbuild import compile_c

LIMIT = 3600.0  # s of simulated time, the kinematic engine's default limit


def build(source: Path, out: Path, target: str | None = None) -> tuple[Controller, int]:
    """``ggc firmware`` on ``source`` into ``out``, compiled strictly, loaded; and |V|."""
    args = ["firmware", str(source), "-o", str(out), "-q"] + (["--target", target] if target else [])
    assert main(args) == 0
    for c in ("ggc_controller.c", "ggc_rules.c"):
        compile_c(out / (c + ".o"), [out / c], ["-Wconversion", "-c"])
    return load_controller(out), len(compile_source(str(source), target).ruleset.target.nodes)


def assemble(ctl: Controller, n: int, seed: int, loss: float = 0.0, msi: float | None = None,
             limit: float = LIMIT) -> SwarmWorld:
    w = SwarmWorld(ctl, n, KinematicParams(), seed, Config(msi=msi), loss=loss, check="raise")
    while w.time < limit and not w.completed:
        w.step()
    return w


def assert_assembled(w: SwarmWorld, n: int) -> None:
    assert w.completed, f"not complete by {w.time:.0f} s: structures {[len(s) for s in w.structures()]}"
    assert w.completed_size == n and w.structures()[0] == list(range(n)) and w.violations == []


@pytest.fixture(scope="module")
def snake5(tmp_path_factory) -> tuple[Controller, int]:
    return build(GRAMMARS / "snake5.gg", tmp_path_factory.mktemp("snake5"))


@pytest.mark.parametrize("seed", [1, 2])
def test_snake5_assembles(snake5, seed):
    ctl, n = snake5
    assert_assembled(assemble(ctl, n, seed), n)


def test_snake5_assembles_with_message_loss(snake5):
    ctl, n = snake5
    w = assemble(ctl, n, 3, loss=0.1)
    assert_assembled(w, n)
    assert w.lost > 0


def test_snake5_assembles_with_asa(snake5):
    ctl, n = snake5
    assert_assembled(assemble(ctl, n, 4, msi=60.0), n)


@pytest.fixture(scope="module")
def klavins(tmp_path_factory) -> tuple[Controller, int]:
    return build(GRAMMARS / "klavins.gg", tmp_path_factory.mktemp("klavins"))


def test_klavins_tables_have_a_join_with_ports(klavins):
    ctl, n = klavins
    assert n == 4
    # r3 is the join (q q => r - r, both sides in structures); r1 and r2 the pair and its reversal.
    rules = {e["rule"]: (e["own"], e["partner"], e["own_port"], e["partner_port"])
             for e in ctl.tables["entries"] if e["action"] == "connect" and e["role"] == 0}
    assert rules == {1: (0, 0, "N", "S"), 3: (2, 2, "E", "W")}


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_klavins_pairs_join_into_a_line_of_four(klavins, seed):
    """Two pairs p - q form from free modules; the pilot of one carries its pair to the other's
    offer and the join q q => r - r is applied on both sides as the connector closes."""
    ctl, n = klavins
    w = assemble(ctl, n, seed)
    assert_assembled(w, n)
    assert w.applied[3] == 1 and sorted(w.state.tolist()) == [1, 1, 3, 3]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_klavins_joins_with_message_loss(klavins, seed):
    ctl, n = klavins
    w = assemble(ctl, n, seed, loss=0.1)
    assert_assembled(w, n)
    assert w.lost > 0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_klavins_with_eight_modules_builds_one_line_of_four(klavins, seed):
    """Eight modules: the first line of four completes with exactly 4 modules; the others are
    free modules or pairs (the grammar allows a second line later)."""
    ctl, _ = klavins
    w = assemble(ctl, 8, seed)
    assert w.completed and w.completed_size == 4 and w.violations == []
    sizes = [len(s) for s in w.structures()]
    assert sizes[0] == 4 and all(k == 2 for k in sizes[1:])


@pytest.fixture(scope="module")
def hexapod(tmp_path_factory) -> tuple[Controller, int]:
    return build(GRAMMARS / "hexapod.gg", tmp_path_factory.mktemp("hexapod"))


@pytest.mark.slow
@pytest.mark.parametrize(("loss", "msi", "seed"), [(0.0, None, 2), (0.0, 60.0, 1), (0.1, 60.0, 3)])
def test_hexapod_assembles(hexapod, loss, msi, seed):
    ctl, n = hexapod
    assert n == 23
    assert_assembled(assemble(ctl, n, seed, loss=loss, msi=msi), n)


@pytest.mark.slow
def test_the_lock_without_asa_is_bounded(hexapod):
    """Hexapod seed 1 without ASA: by 600 s two structures hold every module and keep shedding
    and regaining their tips. Without a stall time they are still two at 2400 s; with it (900
    s), one decomposes and the hexapod completes."""
    ctl, n = hexapod
    locked = SwarmWorld(ctl, n, KinematicParams(), 1, Config(stall_time=None), check="raise")
    while locked.time < 2400.0 and not locked.completed:
        locked.step()
    assert not locked.completed and len(locked.structures()) == 2
    assert_assembled(assemble(ctl, n, 1), n)


@pytest.mark.slow
def test_star_assembles(tmp_path):
    ctl, n = build(GRAMMARS / "star.gg", tmp_path)
    assert_assembled(assemble(ctl, n, 1), n)


def test_snake10_assembles(tmp_path):
    ctl, n = build(GRAMMARS / "snakes.gg", tmp_path, "snake10")
    assert n == 10
    assert_assembled(assemble(ctl, n, 1, msi=60.0), n)


@pytest.mark.slow
@pytest.mark.parametrize(("grammar", "n_nodes"), [("comb", 18), ("deeptree", 16)])
def test_pocketed_grammars_assemble(grammar, n_nodes, tmp_path):
    """The compact layouts of the comb and the deep tree have docking cells in pockets as wide
    as a module (a tooth's second module between two others): the joiner lines up on the
    slide's axis before it slides in."""
    ctl, n = build(GRAMMARS / f"{grammar}.gg", tmp_path)
    assert n == n_nodes
    assert_assembled(assemble(ctl, n, 1, msi=60.0), n)


@pytest.mark.slow
@pytest.mark.parametrize(("size", "seed"), [(3, 1), (6, 2), (9, 3), (12, 4), (15, 5)])
def test_random_trees_assemble(size, seed, tmp_path):
    _, edges = random_tree(size, seed)
    src = tmp_path / f"r{size}.gg"
    src.write_text(tree_to_gg(f"r{size}", edges), encoding="utf-8")
    ctl, n = build(src, tmp_path / "fw")
    assert n == size
    assert_assembled(assemble(ctl, n, seed, msi=60.0), n)


def test_run_swarm_results_have_the_engines_format(snake5):
    ctl, n = snake5
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    res, w = run_swarm(rs, n, SimParams(max_time=LIMIT), 1, controller=ctl)
    assert res.completed and res.time == round(w.time, 9) and res.steps == w.steps
    assert res.applications["construct"] == res.dockings >= n - 1
    assert sum(res.applications[k] for k in ("construct", "destroy", "communicate")) == sum(w.applied.values())
    assert res.series.largest[-1] == n and res.series.histogram[-1] == ((n, 1),)
    ref = run_world(rs, n, SimParams(max_time=10.0), 1)[0].to_json()
    got = res.to_json()
    assert sorted(got) == sorted(ref) and sorted(got["kinematic"]) == sorted(ref["kinematic"])
    assert sorted(got["series"]) == sorted(ref["series"])


def _times(run, seeds: range) -> list[float]:
    """Completion times, unfinished trials as the limit (they count as slowest)."""
    return [r.time if r.time is not None else LIMIT for r in (run(s) for s in seeds)]


@pytest.mark.slow
def test_controller_is_not_slower_than_the_python_engine_on_snake5(snake5):
    """The firmware world against the Python decision logic (the differential reference): the
    same grammar, exactly 5 modules, 24 seeds each. They do not agree: the firmware world is
    faster here (seeds 1-6: 86-446 s against 1,176-2,186 s; a two-sided Mann-Whitney U test
    gives p ~ 1e-7: seed room, in an arena of side 8 the Python world's straight snake must seed
    within a band 0.07 wide, the firmware layout's 2 x 3 one within about 2; docs/kinematic.md),
    so the test asserts the direction that matters for the protocol: a
    one-sided test at alpha = 0.01 must not find the firmware world slower (with 24 + 24
    trials it has power 0.8 against a shift of about one standard deviation)."""
    ctl, n = snake5
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    p = SimParams(max_time=LIMIT)
    seeds = range(1, 25)
    fw = _times(lambda s: run_swarm(rs, n, p, s, controller=ctl)[0], seeds)
    py = _times(lambda s: run_world(rs, n, p, s)[0], seeds)
    assert mannwhitneyu(fw, py, alternative="greater").pvalue > 0.01, (fw, py)
