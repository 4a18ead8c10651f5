"""Simulation results as ``ggc-sim/1`` JSON (docs/simulate.md): the run's parameters, its summary
and one trial a line. The reader is :func:`ggc.sim.results.load_results`. ``ggc simulate`` and
the thesis's experiments (:mod:`ggc.experiments`) write with it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from ggc.emit._header import header
from ggc.sim.engine import get_engine
from ggc.sim.metrics import TrialResult, summarize
from ggc.sim.results import FORMAT, RunSpec

__all__ = ["convert"]


def convert(spec: RunSpec, results: Sequence[TrialResult], *, source: str | None = None,
            series: bool = True) -> str:
    """The ggc-sim/1 text of the ``results`` of ``spec`` (``source``: the input they were made
    from; without ``series`` the trials leave out their sampled progress)."""
    return _dump(_document(spec, results, source, with_series=series))


def _number(x: float) -> float | int:
    return int(x) if float(x).is_integer() and abs(x) < 2**53 else x


def _document(spec: RunSpec, results: Sequence[TrialResult], source: str | None = None,
                     with_series: bool = True) -> dict[str, Any]:
    engine = get_engine(spec.engine)
    asa = spec.params.asa
    params: dict[str, Any] = {
        "engine": spec.engine, "time_unit": engine.time_unit, "modules": spec.n_modules,
        "frr": _number(float(spec.ruleset.frr)), "trials": spec.trials, "seed": spec.seed,
        "max_time": None if spec.max_time is None else _number(spec.max_time),
        "asa": None if asa is None else {"msi": _number(asa.msi), "mpp": _number(asa.mpp),
                                         "psplit": _number(asa.psplit)},
    }
    doc: dict[str, Any] = header(FORMAT, source=source)
    doc["target"] = {"name": spec.ruleset.target.name, "size": spec.ruleset.target.size}
    doc["rules"] = len(spec.ruleset.rules)
    doc["parameters"] = params
    doc["summary"] = summarize(results).to_json()
    doc["trials"] = [r.to_json(with_series) for r in results]
    return doc


def _dump(doc: dict[str, Any]) -> str:
    """Deterministic text: fixed key order, one trial per line."""
    head = {k: v for k, v in doc.items() if k != "trials"}
    enc = json.JSONEncoder(ensure_ascii=False, separators=(", ", ": "), allow_nan=False).encode
    lines = ["{"]
    for k, v in head.items():
        lines.append(f"  {enc(k)}: {enc(v)},")
    lines.append('  "trials": [')
    lines.append(",\n".join("    " + enc(t) for t in doc["trials"]))
    lines.append("  ]")
    lines.append("}")
    return "\n".join(lines) + "\n"
