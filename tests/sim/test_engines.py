"""Engines: the table of engines, determinism, sampling, ASA with MPP 0, completion detection.
(The two kernels against each other: tests/sim/kernel/test_parity.py.)"""

from __future__ import annotations

import subprocess
import sys

import pytest

import ggc.sim.engine
from ggc.sim import ASAParams, Engine, SimParams, get_engine
from ggc.sim.engine import DEFAULT_MAX_TIME, engine_names, register_engine
from ggc.sim.kernel import RC_BUFFER, RC_CHECK, KernelState, pykernel
from ggc.sim.model import build_model, tree_canonical
from tests.sim.helpers import grammar, hand_ruleset

ENGINES = ["kinematic", "kinematic-ps", "kinematic-reference", "ssa", "thesis"]


@pytest.mark.parametrize("name", ENGINES)
def test_every_engine_is_in_the_table_and_follows_the_protocol(name: str) -> None:
    assert list(engine_names()) == ENGINES
    e = get_engine(name)
    assert isinstance(e, Engine)
    assert e.name == name
    assert DEFAULT_MAX_TIME[name] > 0


def test_the_table_needs_no_import_and_importing_an_engine_registers_nothing() -> None:
    # A fresh interpreter (the test process has imported everything already). The limits are
    # read before anything asks for an engine, so a registration on import would show.
    code = (
        "import sys\n"
        "from ggc.sim.engine import DEFAULT_MAX_TIME, engine_names\n"
        "limits = dict(DEFAULT_MAX_TIME)\n"
        "names = engine_names()\n"
        "assert 'ggc.sim.kinematic.engine' not in sys.modules\n"
        "import ggc.sim.kinematic.engine\n"
        "assert engine_names() == names and DEFAULT_MAX_TIME == limits\n"
        "print(' '.join(names))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ENGINES


def test_register_engine_adds_an_engine(monkeypatch: pytest.MonkeyPatch) -> None:
    class Fake:
        name = "fake"
        time_unit = "ticks"

        def run(self, ruleset, n_modules, params, seed):  # type: ignore[no-untyped-def]
            return get_engine("thesis").run(ruleset, n_modules, params, seed)

    # A copy of the table for this test, so that the fake engine does not outlive it.
    monkeypatch.setattr(ggc.sim.engine, "_ENGINES", dict(ggc.sim.engine._ENGINES))
    register_engine("fake", Fake)
    assert "fake" in engine_names()
    assert get_engine("fake").run(grammar("snake5"), 5, SimParams(), 3) == \
        get_engine("thesis").run(grammar("snake5"), 5, SimParams(), 3)


def test_an_unknown_engine_is_a_key_error() -> None:
    with pytest.raises(KeyError):
        get_engine("fake")


@pytest.mark.parametrize("engine", ["thesis", "ssa"])
def test_same_seed_same_result(engine: str) -> None:
    rs = grammar("hexapod")
    p = SimParams(max_time=4000 if engine == "thesis" else 40.0, asa=ASAParams(40 if engine == "thesis" else 2.0, 0.6, 0.3))
    a = get_engine(engine).run(rs, 23, p, 11)
    b = get_engine(engine).run(rs, 23, p, 11)
    c = get_engine(engine).run(rs, 23, p, 12)
    assert a == b
    assert a != c


@pytest.mark.parametrize("engine", ["thesis", "ssa"])
def test_sampling_does_not_change_the_trajectory(engine: str) -> None:
    rs = grammar("hexapod")
    a = get_engine(engine).run(rs, 23, SimParams(sample_cap=4), 5)
    b = get_engine(engine).run(rs, 23, SimParams(sample_cap=512), 5)
    assert (a.time, a.steps, a.applications) == (b.time, b.steps, b.applications)
    assert len(a.series.time) <= 5 and len(b.series.time) > 5


@pytest.mark.parametrize("engine", ["thesis", "ssa"])
def test_mpp_zero_is_plain_rsgp_exactly(engine: str) -> None:
    rs = grammar("hexapod")
    for seed in range(4):
        plain = get_engine(engine).run(rs, 23, SimParams(), seed)
        asa = get_engine(engine).run(rs, 23, SimParams(asa=ASAParams(msi=50 if engine == "thesis" else 1.0,
                                                                         mpp=0.0, psplit=1.0)), seed)
        assert asa.messages_received == 0
        assert asa.messages_sent > 0
        assert (asa.time, asa.steps, asa.applications) == (plain.time, plain.steps, plain.applications)


def test_completed_trials_end_with_a_complete_largest_structure() -> None:
    rs = grammar("hexapod")
    for engine in ("thesis", "ssa"):
        r = get_engine(engine).run(rs, 23, SimParams(), 3)
        assert r.completed and r.time == r.end_time
        assert r.series.largest[-1] == 23
        assert r.applications["construct"] - r.applications["destroy"] == 22


def test_time_limit_gives_an_incomplete_trial() -> None:
    r = get_engine("thesis").run(grammar("hexapod", 1.0), 23, SimParams(max_time=50), 0)
    assert not r.completed and r.time is None and r.end_time == 50


def test_completion_is_isomorphism_not_size() -> None:
    # Target: a star with three arms (4 modules). These rules only grow paths, so components of
    # size 4 appear all the time, but none is the target.
    rs = hand_ruleset([("c", "x"), ("c", "y"), ("c", "z")], [
        ("construct", ("A", "A"), ("S", "E"), 5, None),
        ("construct", ("E", "A"), ("P", "E"), 5, None),
        ("destroy", ("S", "E"), ("A", "A"), 1, 1),
        ("destroy", ("P", "E"), ("E", "A"), 1, 2),
    ])
    for engine in ("thesis", "ssa"):
        r = get_engine(engine).run(rs, 4, SimParams(max_time=300 if engine == "thesis" else 30.0), 1)
        assert not r.completed
    # The kernel did report size-4 components (each one a path, so rejected).
    model = build_model(rs)
    state = KernelState(model, 4, 1, 8)
    checks = 0
    while state.t < 4 * 300:
        rc = pykernel.thesis_run(state, 4 * 300)
        if rc == RC_BUFFER:
            state.thin_samples()
        elif rc == RC_CHECK:
            checks += 1
            members, edges = state.component_members(int(state.check_comp))
            assert len(members) == 4 and tree_canonical(members, edges) != model.target_canonical
    assert checks > 0
    # ... and the same grammar with a path target completes.
    path = hand_ruleset([("a", "b"), ("b", "c"), ("c", "d")], [
        ("construct", ("A", "A"), ("S", "E"), 5, None),
        ("construct", ("E", "A"), ("P", "E"), 5, None),
        ("destroy", ("S", "E"), ("A", "A"), 1, 1),
        ("destroy", ("P", "E"), ("E", "A"), 1, 2),
    ])
    assert get_engine("thesis").run(path, 4, SimParams(max_time=300), 1).completed


def test_tree_canonical() -> None:
    path = tree_canonical([0, 1, 2, 3], [(0, 1), (1, 2), (2, 3)])
    assert tree_canonical([5, 6, 7, 8], [(7, 5), (8, 6), (5, 6)]) == path
    assert tree_canonical([0, 1, 2, 3], [(0, 1), (0, 2), (0, 3)]) != path
    assert tree_canonical([0, 1, 2], [(0, 1)]) == -1  # not a tree: too few edges
    assert tree_canonical([0, 1, 2, 3], [(0, 1), (1, 0), (2, 3)]) == -1  # disconnected


def test_each_side_counts_in_the_rule_tables() -> None:
    m = build_model(grammar("snake5"))
    free = m.free
    rows = range(m.cand_start[free], m.cand_start[free] + m.cand_count[free])
    sides = sorted((int(m.cand_rule[i]), int(m.cand_side[i])) for i in rows)
    assert (0, 0) in sides and (0, 1) in sides  # A A is listed for both sides
    assert m.cand_total[free] == pytest.approx(sum(6.0 for _ in sides))


@pytest.mark.parametrize("engine", ["thesis", "ssa"])
def test_bad_module_count_is_rejected(engine: str) -> None:
    with pytest.raises(ValueError):
        get_engine(engine).run(grammar("snake5"), 1, SimParams(), 0)
