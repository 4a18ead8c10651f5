"""The firmware world (engine ``kinematic``) against the Python reference (``kinematic-reference``).

They implement different protocols (docs/kinematic.md, "Differential reference"), so what must
agree is what the rule set decides: every pair application the firmware world commits is a rule
of the rule set applied, as its two sides, to the states the two modules had (checked every step,
from the rule set itself, not from the firmware's tables), the completed structure has exactly
|V| modules with the target's final labels, and both worlds complete within the horizon. Their
completion times may differ (protocol, layout, rates): the slow tier measures the difference
with a two-sided Mann-Whitney U test (alpha 0.05; with n trials per world, power 0.8 against a
normal shift of d standard deviations, d = sqrt(2 (z_0.975 + z_0.8)^2 (pi / 3) / n): 1.0 for
n = 16, 1.4 for n = 8) and requires only the same order of magnitude (medians within a factor
of 20 of each other). snake5 runs among 8 modules (the thesis's scenario): with exactly 5 the
Python world leaves 5 of 16 seeds unfinished at 3600 s (docs/kinematic.md).
"""

from __future__ import annotations

import statistics
from typing import Any

import numpy as np
import pytest
from scipy.stats import mannwhitneyu  # type: ignore[import-untyped]

from ggc.experiments.firmware import install
from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.engine import get_engine
from ggc.sim.kinematic.engine import firmware_controller, run_swarm
from ggc.sim.kinematic.swarm import SwarmWorld
from ggc.sim.params import SimParams
from tests.sim.helpers import grammar


@pytest.fixture(autouse=True)
def _firmware() -> None:
    install()


class Referee:
    """Checks, after every step of a firmware world, each pair application against the rule set."""

    def __init__(self, rs: RuleSet, tables: dict[str, Any]) -> None:
        self.rules = {r.id: r for r in rs.rules}
        self.label = {int(s["code"]): str(s["label"]) for s in tables["states"]}
        self.ledger: np.ndarray[Any, Any] | None = None
        self.link: np.ndarray[Any, Any] | None = None
        self.checked = 0

    def __call__(self, w: SwarmWorld) -> None:
        out = w.hal_out
        if self.ledger is not None and self.link is not None:
            for i in np.nonzero((out["applied_rule"] > 0) & (out["applied_role"] == 0))[0].tolist():
                rule = self.rules[int(out["applied_rule"][i])]
                j = int(self.link[i, int(out["applied_port"][i])])
                assert j >= 0, f"t={w.time:.1f}: rule r{rule.id} applied by {i} without a partner"
                assert int(out["applied_rule"][j]) == rule.id and int(out["applied_role"][j]) == 1
                before = (self.label[int(self.ledger[i])], self.label[int(self.ledger[j])])
                after = (self.label[int(w.ledger[i])], self.label[int(w.ledger[j])])
                assert before == rule.lhs and after == rule.rhs, (w.time, rule, before, after)
                self.checked += 1
        self.ledger = w.ledger.copy()
        self.link = w.link.copy()


def _referee_run(rs: RuleSet, n: int, seed: int, params: SimParams) -> tuple[SwarmWorld, Referee]:
    fw = firmware_controller(rs)
    ref = Referee(rs, fw.controller.tables)
    res, w = run_swarm(rs, n, params, seed, fw.controller, on_step=ref)
    assert res.completed, f"seed {seed}: not complete by {res.end_time} s"
    return w, ref


def _assert_the_target(w: SwarmWorld, rs: RuleSet, ref: Referee) -> None:
    members = w.structures()[0]
    assert w.completed_size == len(members) == rs.target.size
    assert sorted(ref.label[int(w.ledger[i])] for i in members) == sorted(rs.target.final_labels or ())


def test_every_application_is_a_rule_of_the_rule_set_on_the_states_the_pair_had() -> None:
    rs = grammar("snake5")
    w, ref = _referee_run(rs, 5, 1, SimParams(max_time=3600.0))
    assert ref.checked >= 4  # at least the four constructions of the snake
    _assert_the_target(w, rs, ref)


@pytest.mark.slow
def test_every_application_of_a_hexapod_with_asa_is_a_rule_of_the_rule_set() -> None:
    rs = grammar("hexapod")
    w, ref = _referee_run(rs, 23, 1, SimParams(max_time=7200.0, asa=ASAParams(msi=60)))
    assert ref.checked >= 22
    _assert_the_target(w, rs, ref)


def _times(engine: str, rs: RuleSet, n: int, params: SimParams, seeds: range) -> list[float]:
    e = get_engine(engine)
    out = []
    for s in seeds:
        r = e.run(rs, n, params, s)
        assert r.completed and r.time is not None, f"{engine} seed {s}: not complete by {r.end_time} s"
        assert r.series.largest[-1] == rs.target.size
        out.append(r.time)
    return out


@pytest.mark.slow
@pytest.mark.parametrize(("name", "n", "params", "trials"), [
    ("snake5", 8, SimParams(max_time=3600.0), 16),
    ("hexapod", 23, SimParams(max_time=7200.0, asa=ASAParams(msi=60)), 8),
])
def test_both_worlds_complete_and_their_times_have_the_same_order_of_magnitude(
        name: str, n: int, params: SimParams, trials: int) -> None:
    rs = grammar(name)
    seeds = range(1, 1 + trials)
    fw = _times("kinematic", rs, n, params, seeds)
    py = _times("kinematic-reference", rs, n, params, seeds)
    p = mannwhitneyu(fw, py, alternative="two-sided").pvalue
    ratio = statistics.median(fw) / statistics.median(py)
    print(f"{name}: firmware median {statistics.median(fw):.1f} s, reference {statistics.median(py):.1f} s, "
          f"ratio {ratio:.3g}, two-sided Mann-Whitney U p = {p:.3g}")
    assert 1 / 20 <= ratio <= 20, (fw, py)
