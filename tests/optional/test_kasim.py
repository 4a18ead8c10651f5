"""``ggc export --kappa`` run by KaSim 4 (kappy) as written, for every target of grammars/: the
site graph and the counter abstraction parse with no message, KaSim's static analysis finds no
dead rule, a simulation reaches a complete target and stops there; and the site graph's mean
completion time is ggc's exact one (``ggc analyze --semantics ctmc``), a statistical test."""

from __future__ import annotations

import math
import statistics
from pathlib import Path
from typing import Any

import pytest

from ggc.analyze import analyse
from ggc.commands.main import main
from ggc.model.chain import build_chain
from ggc.pipeline import compile_source
from tests.optional.exports import CASES, case_id

kappy = pytest.importorskip("kappy", reason="KaSim 4's Python client: pip install 'ggc-robotics[tools]'")


def _client(path: Path) -> Any:
    """A KaSim client with the model of ``path`` parsed: a message at parsing (KaSim reports a
    rule it ignores as one) raises kappy's KappaError."""
    client = kappy.KappaStd()
    client.add_model_string(path.read_text(), file_id=path.name)
    client.project_parse()
    return client


def _completion(client: Any, seed: int) -> float:
    """The time of the first complete target in one KaSim run (the model stops there and
    plots that instant as its last line)."""
    client.simulation_start(kappy.SimulationParameter(plot_period=1e9, pause_condition="[false]", seed=seed))
    client.wait_for_simulation_stop()
    plot = client.simulation_plot()
    assert plot["legend"] == ["[T]", "Complete"]
    t, complete = plot["series"][0]  # newest first
    log = client.simulation_log_messages()
    client.simulation_delete()
    assert complete >= 1, f"seed {seed}: no complete target when the run stopped at {t}"
    assert "warning" not in log.lower() and "error" not in log.lower(), log
    return float(t)


@pytest.mark.parametrize("counters", [False, True], ids=["sites", "counters"])
@pytest.mark.parametrize(("path", "target"), CASES, ids=case_id)
def test_kasim_runs_the_export_as_written(tmp_path: Path, path: Path, target: str, counters: bool) -> None:
    model = tmp_path / "m.ka"
    assert main(["export", "--kappa", str(path), "--target", target, "-o", str(model)]
                + (["--counters"] if counters else [])) == 0
    client = _client(model)
    try:
        assert client.analyses_dead_rules() == {"dead rules": []}
        assert _completion(client, seed=1) > 0
    finally:
        client.shutdown()


def _mean_completion(gg: Path, out: Path, trials: int, counters: bool = False) -> tuple[float, float, float]:
    """KaSim's mean completion time over ``trials`` seeded runs of the site graph of ``gg`` (or
    its counter abstraction), and ggc's exact mean and standard deviation."""
    model = out / "m.ka"
    assert main(["export", "--kappa", str(gg), "-o", str(model)] + (["--counters"] if counters else [])) == 0
    client = _client(model)
    try:
        times = [_completion(client, seed) for seed in range(1, trials + 1)]
    finally:
        client.shutdown()
    rs = compile_source(str(gg)).ruleset
    exact = analyse(build_chain(rs, rs.modules or rs.target.size, "ctmc"))
    return statistics.fmean(times), exact.expected, exact.std


def test_the_site_graph_has_the_ssa_engines_rates(tmp_path: Path) -> None:
    # Three modules docked E to W: KaSim counts the seed A A on every ordered module pair, so
    # its rate is halved. Exact mean 0.75; without the halving it would be 0.62 (measured), 10
    # standard errors away. Threshold 3.29 standard errors: a false alarm once in 1,000 runs,
    # and the seeds are fixed.
    gg = tmp_path / "tri.gg"
    gg.write_text("target tri {\n    a.E -- b.W\n    b.E -- c.W\n    frr = 2\n}\n")
    trials = 1000
    mean, exact, std = _mean_completion(gg, tmp_path, trials)
    assert exact == pytest.approx(0.75)
    assert abs(mean - exact) < 3.29 * std / math.sqrt(trials)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "counters"), [("snake5", False), ("star", False), ("snake5", True)])
def test_the_snake_and_the_star_complete_in_kasim_as_ggc_computes(tmp_path: Path, name: str,
                                                                  counters: bool) -> None:
    # As above; the snake's seed pairs b1 with b1 (a symmetric left-hand side, which KaSim does
    # not divide by its automorphisms: without the halving its mean is 2.27 against 1.45).
    from tests.conftest import GRAMMARS

    trials = 1000
    mean, exact, std = _mean_completion(GRAMMARS / f"{name}.gg", tmp_path, trials, counters)
    assert abs(mean - exact) < 3.29 * std / math.sqrt(trials)
