"""Running trials: one trial as a unit of work, and the same results with or without workers."""

from __future__ import annotations

import pickle

from ggc.sim import SimParams, get_engine
from ggc.sim.results import RunSpec, Trial, run_trial, run_trials
from ggc.sim.sweep import Grid, run_sweep
from tests.sim.helpers import grammar


def test_a_trial_survives_pickling_and_runs_as_its_engine_would() -> None:
    trial = Trial(grammar("snake5"), "ssa", 6, SimParams(max_time=50.0, sample_cap=8), 4)
    assert pickle.loads(pickle.dumps(trial)) == trial
    assert run_trial(trial) == get_engine("ssa").run(trial.ruleset, 6, trial.params, 4)


def test_worker_processes_give_the_same_trials_and_sweeps() -> None:
    rs = grammar("snake5")
    spec = RunSpec(rs, "thesis", 6, SimParams(sample_cap=8), 10, 3)
    alone = run_trials(spec, 1)
    assert [r.seed for r in alone] == [10, 11, 12]
    assert run_trials(spec, 2) == alone
    grid = Grid(frr=(3.0, 6.0), modules=(6,))
    assert run_sweep(rs, "thesis", grid, 2, 5, None, jobs=2) == run_sweep(rs, "thesis", grid, 2, 5, None)
