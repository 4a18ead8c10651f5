"""emit.sim_results: ggc-sim/1 text, one trial a line, read back by load_results."""

from __future__ import annotations

import json
from pathlib import Path

from ggc.emit import sim_results
from ggc.pipeline import compile_source
from ggc.sim.metrics import TrialResult
from ggc.sim.params import SimParams
from ggc.sim.results import FORMAT, RunSpec, load_results, run_trials
from ggc.version import __version__
from tests.conftest import GRAMMARS


def _run() -> tuple[RunSpec, list[TrialResult]]:
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    spec = RunSpec(rs, "thesis", 5, SimParams(max_time=10_000), 7, 3)
    return spec, list(run_trials(spec))


def test_the_text_opens_with_its_header_and_reads_back(tmp_path: Path) -> None:
    spec, results = _run()
    text = sim_results.convert(spec, results, source="snake5.gg")
    assert text.startswith(f'{{\n  "format": "{FORMAT}",\n  "generator": "ggc {__version__}",\n'
                           '  "source": "snake5.gg",\n')
    lines = text.splitlines()
    assert len(lines) == lines.index('  "trials": [') + len(results) + 3
    path = tmp_path / "r.json"
    path.write_text(text, encoding="utf-8")
    doc = load_results(str(path))
    assert [t["seed"] for t in doc["trials"]] == [7, 8, 9]
    assert "source" not in json.loads(sim_results.convert(spec, results))


def test_without_series_the_trials_leave_out_their_progress() -> None:
    spec, results = _run()
    with_series = json.loads(sim_results.convert(spec, results))["trials"]
    without = json.loads(sim_results.convert(spec, results, series=False))["trials"]
    assert all("series" in t for t in with_series) and not any("series" in t for t in without)
    assert [{k: v for k, v in t.items() if k != "series"} for t in with_series] == without
