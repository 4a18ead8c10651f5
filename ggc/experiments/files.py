"""Experiment files: a TOML document that describes one run or one sweep — the input, the
engine, seeds, trials, ASA, the kinematic world's parameters, the grid, the outputs — and
:func:`execute`, which runs it (``ggc run EXPERIMENT.toml``). docs/experiments.md describes the
fields; ``experiments/*.toml`` are the shipped ones.

Paths in the file are relative to the file itself (the input) or to the output folder (the
outputs). Every results file written records the experiment file's SHA-256 beside the input's,
the versions and every parameter (:func:`ggc.sim.results.reproducibility`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ggc.diagnostics import Diagnostic, GgcError
from ggc.emit import sim_results
from ggc.errorcodes import BAD_EXPERIMENT
from ggc.inputs import read_source
from ggc.output import write_output
from ggc.plotting import DEFAULT_DPI, MAX_DPI, plot_format
from ggc.progress import ProgressFactory
from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.params import SimParams

__all__ = ["Experiment", "Outputs", "read_experiment", "execute", "checkout_record", "FIGURES", "KINDS"]

KINDS = ("run", "sweep")
#: The figure of a run (``sweep`` is the only figure of a sweep).
FIGURES = ("run", "progress", "seeds", "histogram", "sweep")
_GRID_KEYS = ("frr", "modules", "msi", "mpp", "psplit")
#: The most points a sweep's grid may have (the product of its lists' lengths): checked before
#: the grid is built, so that a file of a few lists cannot ask for 10^9 points.
MAX_GRID_POINTS = 10_000
#: The most bins a histogram is given.
MAX_BINS = 10_000


@dataclass(frozen=True, slots=True)
class Outputs:
    """What an experiment writes, relative to the output folder."""

    results: str
    plot: str | None = None
    figure: str = "run"
    x: str | None = None
    group: str | None = None
    logy: bool = False
    title: str | None = None
    dpi: float = DEFAULT_DPI
    bins: int = 20
    series: bool = True


@dataclass(frozen=True, slots=True)
class Experiment:
    """An experiment file, read and checked."""

    path: str
    sha256: str
    name: str
    kind: str
    description: str
    #: The input's path, resolved, and as the file writes it (relative to the file).
    input: str
    input_as_written: str
    target: str | None
    frr: float | None
    engine: str
    modules: int | None
    trials: int
    seed: int
    max_time: float | None
    sample_cap: int
    asa: ASAParams | None
    kinematic: Mapping[str, Any]
    grid: Mapping[str, tuple[Any, ...]]
    outputs: Outputs


class _Fields:
    """One table of the file: typed look-ups that name the field in their errors, and a check
    that no field is left unread (a misspelt field is an error, not silently ignored)."""

    def __init__(self, path: str, table: str, data: Any) -> None:
        if not isinstance(data, dict):
            self._fail(path, f"[{table}] must be a table" if table != "file" else "not a TOML document")
        self.path, self.table, self.data = path, table, data
        self.used: set[str] = set()

    @staticmethod
    def _fail(path: str, message: str) -> Any:
        raise GgcError(Diagnostic(message, BAD_EXPERIMENT, path=path,
                                  hint="docs/experiments.md lists the fields"))

    def get(self, key: str, kinds: tuple[type, ...], default: Any = None, required: bool = False) -> Any:
        self.used.add(key)
        if key not in self.data:
            if required:
                self._fail(self.path, f"the file needs a [{key}] table" if self.table == "file"
                           else f"[{self.table}] needs '{key}'")
            return default
        v = self.data[key]
        if isinstance(v, bool) and bool not in kinds or not isinstance(v, kinds):
            names = " or ".join(k.__name__ for k in kinds)
            self._fail(self.path, f"[{self.table}] {key} must be {names}, not {v!r}")
        return v

    def number(self, key: str, default: Any = None, required: bool = False, positive: bool = True) -> Any:
        v = self.get(key, (int, float), default, required)
        if v is not None and (not math.isfinite(v) or (positive and not v > 0) or (not positive and v < 0)):
            self._fail(self.path, f"[{self.table}] {key} must be a {'positive' if positive else 'non-negative'} "
                                  f"finite number, not {v!r}")
        return v

    def done(self) -> None:
        extra = sorted(set(self.data) - self.used)
        if extra:
            self._fail(self.path, f"[{self.table}] has no field '{extra[0]}'")


def read_experiment(path: str) -> Experiment:
    """The experiment file at ``path``, checked (GgcError ``bad-experiment`` naming the field
    otherwise)."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # the same parser, before it joined the standard library
        import tomli as tomllib

    text = read_source(path).text
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise GgcError(Diagnostic(f"not TOML: {exc}", BAD_EXPERIMENT, path=path)) from None
    top = _Fields(path, "file", doc)
    e = _Fields(path, "experiment", top.get("experiment", (dict,), required=True))
    name = e.get("name", (str,), os.path.splitext(os.path.basename(path))[0])
    kind = e.get("kind", (str,), required=True)
    if kind not in KINDS:
        _Fields._fail(path, f"[experiment] kind is one of {', '.join(KINDS)}, not {kind!r}")
    description = e.get("description", (str,), "")
    e.done()
    i = _Fields(path, "input", top.get("input", (dict,), required=True))
    here = os.path.dirname(os.path.abspath(path))
    input_as_written = i.get("file", (str,), required=True)
    input_path = os.path.normpath(os.path.join(here, input_as_written))
    target = i.get("target", (str,))
    frr = i.number("frr")
    i.done()
    s = _Fields(path, "simulation", top.get("simulation", (dict,), {}))
    engine = s.get("engine", (str,), "thesis")
    modules = s.get("modules", (int,))
    trials = s.get("trials", (int,), 10)
    seed = s.get("seed", (int,), 0)
    max_time = s.number("max_time")
    sample_cap = s.get("sample_cap", (int,), 256 if kind == "run" else 8)
    s.done()
    if trials < 1 or seed < 0 or sample_cap < 2 or (modules is not None and modules < 2):
        _Fields._fail(path, "[simulation] needs trials >= 1, seed >= 0, sample_cap >= 2 and modules >= 2")
    asa = None
    if "asa" in doc:
        a = _Fields(path, "asa", top.get("asa", (dict,)))
        msi, mpp, psplit = (float(a.number("msi", 50)), float(a.number("mpp", 1.0)),
                            float(a.number("psplit", 0.0, positive=False)))
        a.done()
        if not (0 <= mpp <= 1 and 0 <= psplit <= 1):
            _Fields._fail(path, "[asa] mpp and psplit are probabilities (from 0 to 1)")
        asa = ASAParams(msi=msi, mpp=mpp, psplit=psplit)
    kin = top.get("kinematic", (dict,), {})
    known = {f.name for f in dataclasses.fields(KinematicParams)}
    for k in kin:
        if k not in known:
            _Fields._fail(path, f"[kinematic] has no field '{k}' (KinematicParams has {', '.join(sorted(known))})")
    if kin and not engine.startswith("kinematic"):
        _Fields._fail(path, f"[kinematic] is for a kinematic engine, not {engine!r}")
    grid: dict[str, tuple[Any, ...]] = {}
    if kind == "sweep":
        g = _Fields(path, "grid", top.get("grid", (dict,), required=True))
        size = math.prod(len(v) for k, v in g.data.items() if k in _GRID_KEYS and isinstance(v, list))
        if size > MAX_GRID_POINTS:
            _Fields._fail(path, f"[grid] has {size:,} points; a sweep has at most {MAX_GRID_POINTS:,}")
        for k in _GRID_KEYS:
            values = g.get(k, (list,))
            if values is not None:
                if not values or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                         and math.isfinite(v) and (v > 0 or k == "psplit" and v == 0)
                                         for v in values):
                    _Fields._fail(path, f"[grid] {k} must be a list of positive finite numbers")
                if k in ("mpp", "psplit") and not all(v <= 1 for v in values):
                    _Fields._fail(path, f"[grid] {k} values are probabilities (from 0 to 1)")
                if k == "modules" and not all(isinstance(v, int) and v >= 2 for v in values):
                    _Fields._fail(path, "[grid] modules must be a list of integers >= 2")
                grid[k] = tuple(values)
        g.done()
        if asa is None and ("mpp" in grid or "psplit" in grid) and "msi" not in grid:
            _Fields._fail(path, "[grid] mpp and psplit are ASA parameters: give msi too")
    elif "grid" in doc:
        top.get("grid", (dict,))
        _Fields._fail(path, "[grid] is for kind = \"sweep\"")
    o = _Fields(path, "output", top.get("output", (dict,), required=True))
    outputs = Outputs(results=o.get("results", (str,), required=True), plot=o.get("plot", (str,)),
                      figure=o.get("figure", (str,), "sweep" if kind == "sweep" else "run"),
                      x=o.get("x", (str,)), group=o.get("group", (str,)), logy=o.get("logy", (bool,), False),
                      title=o.get("title", (str,)), dpi=o.number("dpi", DEFAULT_DPI),
                      bins=o.get("bins", (int,), 20), series=o.get("series", (bool,), True))
    o.done()
    if not outputs.dpi <= MAX_DPI or not 1 <= outputs.bins <= MAX_BINS:
        _Fields._fail(path, f"[output] dpi is at most {MAX_DPI} and bins from 1 to {MAX_BINS:,}")
    if outputs.figure not in FIGURES or (outputs.figure == "sweep") != (kind == "sweep"):
        _Fields._fail(path, f"[output] figure {outputs.figure!r} does not fit a {kind}")
    if outputs.plot is not None and plot_format(outputs.plot) is None:
        _Fields._fail(path, f"[output] plot {outputs.plot!r}: a figure is .png, .pdf or .svg")
    top.used.update({"asa", "kinematic", "grid"})
    top.done()
    return Experiment(path, hashlib.sha256(text.encode("utf-8")).hexdigest(), name, kind, description,
                      input_path, input_as_written, target, None if frr is None else float(frr), engine, modules, trials,
                      seed, None if max_time is None else float(max_time), sample_cap, asa, kin, grid,
                      outputs)


def checkout_record(name: str, grammar: str, kinematic: KinematicParams | None = None) -> dict[str, Any]:
    """The reproducibility record of ``ggc experiment name``'s results, made from the source
    checkout's ``grammars/GRAMMAR.gg`` (:func:`ggc.sim.results.reproducibility`)."""
    from pathlib import Path

    from ggc.sim.results import reproducibility

    path = Path(__file__).resolve().parents[2] / "grammars" / f"{grammar}.gg"
    return reproducibility(f"grammars/{grammar}.gg", path.read_text(encoding="utf-8"),
                           {"command": {"name": "experiment", "arguments": {"name": name}}}, kinematic)


def _kinematic(exp: Experiment) -> KinematicParams | None:
    if not exp.engine.startswith("kinematic"):
        return None
    from ggc.sim.engine import get_engine

    base: KinematicParams = getattr(get_engine(exp.engine), "kparams", KinematicParams())
    fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in exp.kinematic.items()}
    try:
        return dataclasses.replace(base, **fields)
    except (ValueError, TypeError) as exc:
        raise GgcError(Diagnostic(f"[kinematic] {exc}", BAD_EXPERIMENT, path=exp.path)) from None


def execute(exp: Experiment, out_dir: str, jobs: int = 1, progress: ProgressFactory | None = None,
            resume: bool = False) -> str:
    """Run ``exp`` and write its outputs into ``out_dir``; a one-line summary. A sweep keeps a
    journal of its finished trials beside its CSV until it is done, so that ``resume``
    continues an interrupted one (:func:`ggc.sim.sweep.run_sweep`)."""
    from ggc.pipeline import load
    from ggc.sim.engine import engine_names, get_engine
    from ggc.sim.results import reproducibility

    if exp.engine not in engine_names():
        raise GgcError(Diagnostic(f"[simulation] engine {exp.engine!r}: no such engine; "
                                  f"choose one of {', '.join(engine_names())}", BAD_EXPERIMENT, path=exp.path))
    source = read_source(exp.input)
    rs = load(source, exp.target, exp.frr).ruleset
    kp = _kinematic(exp)
    # Paths as written, so that the record does not depend on where the checkout lies.
    record = reproducibility(exp.input_as_written, source.text,
                             {"experiment": {"path": exp.path, "sha256": exp.sha256, "name": exp.name}}, kp)
    unit = get_engine(exp.engine).time_unit
    n = exp.modules if exp.modules is not None else (rs.modules or rs.target.size)
    label = progress(exp.name) if progress is not None else None
    results_path = os.path.join(out_dir, exp.outputs.results)
    plot_path = None if exp.outputs.plot is None else os.path.join(out_dir, exp.outputs.plot)
    if exp.kind == "run":
        return _run(exp, rs, n, kp, unit, record, results_path, plot_path, jobs, label)
    return _sweep(exp, rs, n, kp, unit, results_path, plot_path, jobs, label, resume)


def _run(exp: Experiment, rs: RuleSet, n: int, kp: KinematicParams | None, unit: str, record: dict[str, Any],
         results_path: str, plot_path: str | None, jobs: int, progress: Any) -> str:
    from ggc.sim import plots
    from ggc.sim.metrics import summarize
    from ggc.sim.results import RunSpec, run_trials

    spec = RunSpec(rs, exp.engine, n, SimParams(max_time=exp.max_time, asa=exp.asa, sample_cap=exp.sample_cap),
                   exp.seed, exp.trials, kp)
    res = run_trials(spec, jobs, progress)
    write_output(results_path, sim_results.convert(spec, res, source=os.path.basename(exp.input),
                                                   series=exp.outputs.series, record=record))
    o = exp.outputs
    if plot_path is not None:
        title = o.title or f"{exp.name}: {rs.target.name}, {exp.engine}, N = {n}"
        if o.figure == "progress":
            plots.plot_progress(plot_path, res[:1], rs.target.size, unit, title, o.dpi)
        elif o.figure == "seeds":
            plots.plot_seeds(plot_path, res[:1], unit, title, o.dpi)
        elif o.figure == "histogram":
            plots.plot_histogram(plot_path, res, unit, title, o.bins, o.dpi)
        else:
            plots.plot_run(plot_path, res, rs.target.size, unit, title, None, o.dpi)
    s = summarize(res)
    mean = "-" if s.mean is None else f"{s.mean:.6g}"
    return f"{exp.name}: {s.completed}/{s.trials} trials completed; mean time {mean} {unit}"


def _sweep(exp: Experiment, rs: RuleSet, n: int, kp: KinematicParams | None, unit: str, results_path: str,
           plot_path: str | None, jobs: int, progress: Any, resume: bool) -> str:
    from ggc.sim.plots import plot_sweep
    from ggc.sim.sweep import Grid, journal_path, observations, run_sweep, tidy_csv

    g = exp.grid
    base_msi: tuple[float | None, ...] = (exp.asa.msi,) if exp.asa is not None else (None,)
    grid = Grid(frr=tuple(float(f) for f in g.get("frr", (rs.frr,))),
                modules=tuple(int(m) for m in g.get("modules", (n,))),
                msi=tuple(float(m) for m in g["msi"]) if "msi" in g else base_msi,
                mpp=tuple(float(m) for m in g.get("mpp", (exp.asa.mpp if exp.asa else 1.0,))),
                psplit=tuple(float(m) for m in g.get("psplit", (exp.asa.psplit if exp.asa else 0.0,))))
    journal = journal_path(results_path)
    points = run_sweep(rs, exp.engine, grid, exp.trials, exp.seed, exp.max_time, jobs, None, progress,
                       journal=journal, resume=resume, kinematic=kp)
    write_output(results_path, tidy_csv(points, exp.engine))
    os.unlink(journal)
    o = exp.outputs
    varied = grid.varied() or ["frr"]
    x = o.x or varied[0]
    group = o.group or next((k for k in varied if k != x), None)
    if plot_path is not None:
        plot_sweep(plot_path, observations(points), x, group, unit,
                   o.title or f"{exp.name}: {rs.target.name}, sweep over {', '.join(varied)}", o.logy, o.dpi)
    done = sum(t.completed for p in points for t in p.trials)
    total = sum(len(p.trials) for p in points)
    return f"{exp.name}: {len(points)} grid points, {done}/{total} trials completed"
