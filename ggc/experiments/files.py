"""Experiment files: a TOML document that describes one run, one sweep, one exact analysis or
one grid layout — the input, the engine, seeds, trials, ASA, the kinematic world's parameters,
the grid, the solver's settings, the outputs — and :func:`execute`, which runs it (``ggc run
EXPERIMENT.toml``). docs/experiments.md describes the fields; ``experiments/*.toml`` are the
shipped ones, and every figure of docs/img/ is the output of one of them.

Paths in the file are relative to the file itself (the input) or to the output folder (the
outputs). Every results file written records the experiment file's SHA-256 beside the input's,
the versions and every parameter (:func:`ggc.sim.results.reproducibility`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ggc.diagnostics import Diagnostic, GgcError
from ggc.emit import sim_results
from ggc.errorcodes import BAD_EXPERIMENT, SOLVER_FAILED
from ggc.inputs import read_source
from ggc.output import write_output
from ggc.plotting import DEFAULT_DPI, MAX_DPI, plot_format
from ggc.progress import ProgressFactory
from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.kinematic.params import FIRMWARE_ENGINES, FIRMWARE_ONLY, REFERENCE_ONLY, KinematicParams
from ggc.sim.params import SimParams

__all__ = ["Experiment", "Outputs", "AnalysisSpec", "LayoutSpec", "read_experiment", "execute", "journals",
           "run_journal", "FIGURES", "KINDS", "SHIPPED", "RUN_JOURNAL_FORMAT"]

#: The folder of the shipped experiment files: the checkout's experiments/, installed with the
#: package (and the grammars they read beside it, in ``grammars/``).
SHIPPED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "shipped")

KINDS = ("run", "sweep", "analyze", "layout")
#: The figures each kind can draw; the first is its default (an analysis with an FRR range or
#: ``optimise`` defaults to ``frr``).
FIGURES: dict[str, tuple[str, ...]] = {
    "run": ("run", "progress", "seeds", "histogram", "frame"),
    "sweep": ("sweep",),
    "analyze": ("curve", "frr"),
    "layout": ("layout",),
}
#: Which moment of a recorded kinematic trial ``figure = "frame"`` draws.
FRAMES = ("last", "most-structures")
#: The ASA parameters ``[panels]`` may vary, one run per value.
_PANEL_KEYS = ("msi", "mpp", "psplit")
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
    #: ``figure = "frame"``: which moment, and the most frames a recording keeps.
    frame: str = "last"
    frame_cap: int = 2000
    #: A kinematic run's animation of its first trial (.html or .gif).
    animate: str | None = None


@dataclass(frozen=True, slots=True)
class AnalysisSpec:
    """What ``kind = "analyze"`` solves (the options of ``ggc analyze``)."""

    modules: int | None = None
    semantics: str = "thesis"
    frr_range: tuple[int, int] | None = None
    optimise: bool = False
    curve_points: int = 101
    horizon: float | None = None
    solver: str = "auto"
    max_states: int = 2_000_000


@dataclass(frozen=True, slots=True)
class LayoutSpec:
    """What ``kind = "layout"`` asks of the z3 layout (the options of ``ggc layout``)."""

    timeout: float | None = 60.0
    optimise_time: float = 10.0
    rotate: bool = False
    orient: tuple[tuple[str, str], ...] = ()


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
    #: ``[panels]``: a run repeated for each value of one ASA parameter, drawn side by side.
    panels: tuple[str, tuple[float, ...]] | None = None
    analysis: AnalysisSpec | None = None
    layout: LayoutSpec | None = None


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
    simulates = kind in ("run", "sweep")
    for table in ("simulation", "asa", "kinematic", "grid", "panels"):
        if table in doc and not simulates:
            _Fields._fail(path, f"[{table}] is for kind = \"run\" or \"sweep\", not {kind!r}")
    for table, owner in (("analysis", "analyze"), ("layout", "layout")):
        if table in doc and kind != owner:
            _Fields._fail(path, f"[{table}] is for kind = \"{owner}\"")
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
    reference = [k for k in REFERENCE_ONLY if k in kin]
    if reference and engine in FIRMWARE_ENGINES:
        _Fields._fail(path, f"[kinematic] {reference[0]}: the firmware world of engine {engine!r} has no such "
                            "parameter (it is the Python world's: engine \"kinematic-reference\")")
    firmware = [k for k in FIRMWARE_ONLY if k in kin]
    if firmware and engine.startswith("kinematic") and engine not in FIRMWARE_ENGINES:
        _Fields._fail(path, f"[kinematic] {firmware[0]}: the Python world of engine {engine!r} has no such "
                            "parameter (it is the firmware world's: engine \"kinematic\")")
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
    panels = None
    if "panels" in doc:
        pt = _Fields(path, "panels", top.get("panels", (dict,)))
        if kind != "run" or len(pt.data) != 1:
            _Fields._fail(path, f"[panels] varies one of {', '.join(_PANEL_KEYS)} of a kind = \"run\"")
        key = next(iter(pt.data))
        if key not in _PANEL_KEYS:
            _Fields._fail(path, f"[panels] has no field '{key}' (it varies one of {', '.join(_PANEL_KEYS)})")
        values = pt.get(key, (list,))
        if not values or len(values) > 12 or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                and (v > 0 if key == "msi" else 0 <= v <= 1) for v in values):
            _Fields._fail(path, f"[panels] {key} must be a list of 1 to 12 values "
                                f"({'positive' if key == 'msi' else 'probabilities'})")
        panels = (key, tuple(float(v) for v in values))
    analysis = _analysis_spec(path, top) if kind == "analyze" else None
    layout = _layout_spec(path, top) if kind == "layout" else None
    o = _Fields(path, "output", top.get("output", (dict,), required=True))
    default_figure = FIGURES[kind][0]
    if analysis is not None and (analysis.optimise or analysis.frr_range is not None):
        default_figure = "frr"
    outputs = Outputs(results=o.get("results", (str,), required=True), plot=o.get("plot", (str,)),
                      figure=o.get("figure", (str,), default_figure),
                      x=o.get("x", (str,)), group=o.get("group", (str,)), logy=o.get("logy", (bool,), False),
                      title=o.get("title", (str,)), dpi=o.number("dpi", DEFAULT_DPI),
                      bins=o.get("bins", (int,), 20), series=o.get("series", (bool,), True),
                      frame=o.get("frame", (str,), "last"), frame_cap=o.get("frame_cap", (int,), 2000),
                      animate=o.get("animate", (str,)))
    o.done()
    if not outputs.dpi <= MAX_DPI or not 1 <= outputs.bins <= MAX_BINS:
        _Fields._fail(path, f"[output] dpi is at most {MAX_DPI} and bins from 1 to {MAX_BINS:,}")
    if outputs.figure not in FIGURES[kind]:
        _Fields._fail(path, f"[output] figure {outputs.figure!r} does not fit a {kind} "
                            f"(one of {', '.join(FIGURES[kind])})")
    if outputs.plot is not None and plot_format(outputs.plot) is None:
        _Fields._fail(path, f"[output] plot {outputs.plot!r}: a figure is .png, .pdf or .svg")
    if kind == "layout" and outputs.plot is not None and plot_format(outputs.plot) != ".svg":
        _Fields._fail(path, f"[output] plot {outputs.plot!r}: the layout is drawn as .svg")
    if outputs.frame not in FRAMES or not 2 <= outputs.frame_cap <= 100_000:
        _Fields._fail(path, f"[output] frame is one of {', '.join(FRAMES)} and frame_cap from 2 to 100,000")
    if analysis is not None and outputs.plot is not None:
        if outputs.figure == "frr" and not (analysis.optimise or analysis.frr_range is not None):
            _Fields._fail(path, "[output] figure \"frr\" needs [analysis] optimise = true or frr_range")
        if outputs.figure == "curve" and analysis.curve_points == 0:
            _Fields._fail(path, "[output] figure \"curve\" needs [analysis] curve_points above 0")
    kinematic_only = [k for k, on in (("figure = \"frame\"", outputs.figure == "frame"),
                                      ("animate", outputs.animate is not None)) if on]
    if kinematic_only and not engine.startswith("kinematic"):
        _Fields._fail(path, f"[output] {kinematic_only[0]} is for a kinematic engine, not {engine!r}")
    if outputs.animate is not None and not outputs.animate.lower().endswith((".html", ".gif")):
        _Fields._fail(path, f"[output] animate {outputs.animate!r}: an animation is .html or .gif")
    if panels is not None and outputs.figure not in ("seeds", "run") or (
            panels is not None and outputs.plot is not None and outputs.figure != "seeds"):
        _Fields._fail(path, "[panels] are drawn with figure = \"seeds\"")
    top.used.update({"asa", "kinematic", "grid", "panels", "analysis", "layout"})
    top.done()
    return Experiment(path, hashlib.sha256(text.encode("utf-8")).hexdigest(), name, kind, description,
                      input_path, input_as_written, target, None if frr is None else float(frr), engine, modules, trials,
                      seed, None if max_time is None else float(max_time), sample_cap, asa, kin, grid,
                      outputs, panels, analysis, layout)


def _analysis_spec(path: str, top: _Fields) -> AnalysisSpec:
    a = _Fields(path, "analysis", top.get("analysis", (dict,), {}))
    modules = a.get("modules", (int,))
    semantics = a.get("semantics", (str,), "thesis")
    frr_range = a.get("frr_range", (list,))
    optimise = a.get("optimise", (bool,), False)
    curve_points = a.get("curve_points", (int,), 101)
    horizon = a.number("horizon")
    solver = a.get("solver", (str,), "auto")
    max_states = a.get("max_states", (int,), 2_000_000)
    a.done()
    if modules is not None and not 2 <= modules <= 10**6:
        _Fields._fail(path, "[analysis] modules must be from 2 to 1,000,000")
    if semantics not in ("thesis", "ctmc") or solver not in ("auto", "direct", "iterative"):
        _Fields._fail(path, "[analysis] semantics is thesis or ctmc, solver auto, direct or iterative")
    if not 0 <= curve_points <= 100_000 or not 1 <= max_states <= 10**8:
        _Fields._fail(path, "[analysis] curve_points is from 0 to 100,000, max_states from 1 to 10^8")
    rng = None
    if frr_range is not None:
        if len(frr_range) != 2 or not all(isinstance(v, int) and not isinstance(v, bool) for v in frr_range) \
                or not 1 <= frr_range[0] <= frr_range[1] <= frr_range[0] + 9_999:
            _Fields._fail(path, "[analysis] frr_range is [A, B], integers with 1 <= A <= B < A + 10,000")
        rng = (int(frr_range[0]), int(frr_range[1]))
    return AnalysisSpec(modules, semantics, rng, optimise, curve_points,
                        None if horizon is None else float(horizon), solver, max_states)


def _layout_spec(path: str, top: _Fields) -> LayoutSpec:
    from ggc.layout.model import DEFAULT_OPTIMISE_TIME, DEFAULT_TIMEOUT

    t = _Fields(path, "layout", top.get("layout", (dict,), {}))
    timeout = t.number("timeout", DEFAULT_TIMEOUT, positive=False)
    optimise_time = t.number("optimise_time", DEFAULT_OPTIMISE_TIME, positive=False)
    rotate = t.get("rotate", (bool,), False)
    orient = t.get("orient", (dict,), {})
    t.done()
    if not all(isinstance(v, str) and v in ("N", "E", "S", "W") for v in orient.values()):
        _Fields._fail(path, "[layout] orient maps modules to the side their N port faces: N, E, S or W")
    if orient and not rotate:
        _Fields._fail(path, "[layout] orient needs rotate = true: without it every module faces N")
    return LayoutSpec(float(timeout) if timeout > 0 else None, float(optimise_time), rotate,
                      tuple(sorted(orient.items())))


def journals(exp: Experiment, out_dir: str) -> list[str]:
    """The journals ``exp`` keeps in ``out_dir`` while it runs (none for an analysis or a layout)."""
    from ggc.sim.sweep import journal_path

    results = os.path.join(out_dir, exp.outputs.results)
    if exp.kind == "sweep":
        return [journal_path(results)]
    if exp.kind != "run":
        return []
    if exp.panels is None:
        return [run_journal(results)]
    return [run_journal(_panel_path(results, exp.panels[0], v)) for v in exp.panels[1]]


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
            resume: bool = False, record_path: str | None = None) -> str:
    """Run ``exp`` and write its outputs into ``out_dir``; a one-line summary. A run or a sweep
    keeps a journal of its finished trials beside its results until it is done
    (:func:`journals`), so that ``resume`` continues an interrupted one
    (:func:`ggc.sim.sweep.run_sweep` for a sweep). The results record the
    experiment file as ``record_path`` (default: its path as given)."""
    from ggc.pipeline import load
    from ggc.sim.engine import engine_names, get_engine
    from ggc.sim.results import controller_record, reproducibility

    if exp.engine not in engine_names():
        raise GgcError(Diagnostic(f"[simulation] engine {exp.engine!r}: no such engine; "
                                  f"choose one of {', '.join(engine_names())}", BAD_EXPERIMENT, path=exp.path))
    source = read_source(exp.input)
    results_path = os.path.join(out_dir, exp.outputs.results)
    plot_path = None if exp.outputs.plot is None else os.path.join(out_dir, exp.outputs.plot)
    if exp.kind == "layout":
        return _layout(exp, source, results_path, plot_path)
    if exp.kind == "analyze":
        return _analyze(exp, source, results_path, plot_path, progress)
    rs = load(source, exp.target, exp.frr).ruleset
    kp = _kinematic(exp)
    if exp.engine.startswith("kinematic"):
        from ggc.experiments.firmware import install

        install()
    # Paths as written, so that the record does not depend on where the checkout lies.
    record = reproducibility(exp.input_as_written, source.text,
                             {"experiment": {"path": record_path or exp.path, "sha256": exp.sha256,
                                             "name": exp.name}}, kp, controller_record(exp.engine, rs))
    unit = get_engine(exp.engine).time_unit
    n = exp.modules if exp.modules is not None else (rs.modules or rs.target.size)
    if exp.kind == "run" and exp.panels is not None:
        return _panels(exp, rs, n, kp, unit, record, results_path, plot_path, jobs, progress, resume,
                       _world_time(exp, progress))
    label = progress(exp.name) if progress is not None else None
    each = _world_time(exp, progress)
    if exp.kind == "run":
        animate = None if exp.outputs.animate is None else os.path.join(out_dir, exp.outputs.animate)
        return _run(exp, rs, n, kp, unit, record, results_path, plot_path, animate, jobs, label, resume, each)
    return _sweep(exp, rs, n, kp, unit, results_path, plot_path, jobs, label, resume, each)


def _world_time(exp: Experiment, progress: ProgressFactory | None) -> ProgressFactory | None:
    """The stages of the kinematic trials' world time (``NAME: seed S: world time``, run one at a
    time: :func:`ggc.sim.results.run_trial`); None for the other engines."""
    if progress is None or not exp.engine.startswith("kinematic"):
        return None
    factory = progress
    return lambda label: factory(f"{exp.name}: {label}")


#: The format of a run's journal, ``RESULTS.partial``: a header line, then one finished trial a
#: line (with its series), as a sweep's journal (:data:`ggc.sim.sweep.JOURNAL_FORMAT`).
RUN_JOURNAL_FORMAT = "ggc-run-journal/1"


def _run_key(spec: Any) -> str:
    """What a run journal's trials depend on, so that only the same run resumes it."""
    from ggc.sim.sweep import rules_identity

    what = repr(rules_identity(spec.ruleset) + (spec.engine, spec.n_modules, spec.params, spec.seed,
                                                 spec.trials, spec.kinematic))
    return hashlib.sha256(what.encode("utf-8")).hexdigest()


def _trial_from_journal(d: dict[str, Any]) -> Any:
    from ggc.sim.results import trial_from_json

    t = trial_from_json(d)
    k = d.get("kinematic")
    if k is None:
        return t
    from ggc.sim.kinematic.engine import KinematicTrialResult

    fields = {f.name: getattr(t, f.name) for f in dataclasses.fields(t)}
    return KinematicTrialResult(**fields, distance=float(k["distance"]), failed_dockings=int(k["failed_dockings"]),
                                dockings=int(k["dockings"]), arena=float(k["arena"]), embedding=str(k["embedding"]))


def _journaled_trials(spec: Any, jobs: int, progress: Any, journal: str, resume: bool,
                      each: ProgressFactory | None = None) -> list[Any]:
    """The trials of ``spec`` as :func:`ggc.sim.results.run_trials` gives them, each appended
    to ``journal`` as it finishes; with ``resume``, the journal's trials are kept and only the
    missing ones run (with one job, ``each`` gives every trial a stage of its own, as
    :func:`ggc.sim.results.run_trials` does). Without ``resume`` an existing journal is an error (nothing finished is
    thrown away unasked). The caller removes the journal once the results are written."""
    import multiprocessing
    import sys as _sys
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from ggc.errorcodes import OUTPUT_UNWRITABLE, SWEEP_JOURNAL
    from ggc.sim import results as sim
    from ggc.sim.params import check_trials

    check_trials(spec.trials, spec.n_modules)
    work = [sim.Trial(spec.ruleset, spec.engine, spec.n_modules, spec.params, spec.seed + i, spec.kinematic)
            for i in range(spec.trials)]
    key = _run_key(spec)
    done: dict[int, Any] = {}
    if os.path.exists(journal):
        if not resume:
            raise GgcError(Diagnostic(f"'{journal}' holds the finished trials of an interrupted run", SWEEP_JOURNAL,
                                      path=journal, hint="add --resume to finish that run, or delete the file "
                                                         "to start afresh"))
        from ggc.sim.sweep import read_journal

        done = read_journal(journal, RUN_JOURNAL_FORMAT, "run", key, len(work), _trial_from_journal, "run")

    def fail(exc: OSError) -> GgcError:
        return GgcError(Diagnostic(f"cannot write '{journal}': {exc.strerror or exc}", OUTPUT_UNWRITABLE,
                                   path=journal))

    try:
        log = open(journal, "w", encoding="utf-8")  # closed in the finally below
        log.write(json.dumps({"format": RUN_JOURNAL_FORMAT, "run": key}) + "\n")
        for i in sorted(done):
            log.write(json.dumps({"i": i, "trial": done[i].to_json(True)}) + "\n")
        log.flush()
    except OSError as exc:
        raise fail(exc) from None
    results = dict(done)

    def finished(i: int, r: Any) -> None:
        results[i] = r
        try:
            log.write(json.dumps({"i": i, "trial": r.to_json(True)}) + "\n")
            log.flush()
        except OSError as exc:
            raise fail(exc) from None
        if progress is not None:
            progress(len(results), len(work))

    todo = [i for i in range(len(work)) if i not in done]
    try:
        if jobs <= 1 or len(todo) <= 1:
            for i in todo:
                if each is None:
                    finished(i, sim.run_trial(work[i]))
                else:
                    finished(i, sim.run_trial(work[i], each(f"seed {work[i].seed}: world time")))
        else:
            sim.load_kernel_before_workers([work[i] for i in todo])
            ctx = multiprocessing.get_context("fork" if _sys.platform.startswith("linux") else "spawn")
            init, initargs = sim.worker_setup()
            with ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=ctx, initializer=init,
                                     initargs=initargs) as pool:
                pending = {pool.submit(sim.run_trial, work[i]): i for i in todo}
                try:
                    for f in as_completed(pending):
                        finished(pending[f], f.result())
                except BaseException:  # interrupted: wait for the running trials, not the queued
                    pool.shutdown(wait=False, cancel_futures=True)
                    raise
    finally:
        log.close()
    return [results[i] for i in range(len(work))]


def run_journal(results_path: str) -> str:
    """Where a run writing ``results_path`` keeps its finished trials until it is done."""
    return results_path + ".partial"


def _run(exp: Experiment, rs: RuleSet, n: int, kp: KinematicParams | None, unit: str, record: dict[str, Any],
         results_path: str, plot_path: str | None, animate: str | None, jobs: int, progress: Any,
         resume: bool, each: ProgressFactory | None = None) -> str:
    from ggc.sim import plots
    from ggc.sim.metrics import summarize
    from ggc.sim.results import RunSpec

    spec = RunSpec(rs, exp.engine, n, SimParams(max_time=exp.max_time, asa=exp.asa, sample_cap=exp.sample_cap),
                   exp.seed, exp.trials, kp)
    journal = run_journal(results_path)
    res = _journaled_trials(spec, jobs, progress, journal, resume, each)
    write_output(results_path, sim_results.convert(spec, res, source=os.path.basename(exp.input),
                                                   series=exp.outputs.series, record=record))
    os.unlink(journal)
    o = exp.outputs
    if plot_path is not None:
        title = o.title or f"{exp.name}: {rs.target.name}, {exp.engine}, N = {n}"
        if o.figure == "progress":
            plots.plot_progress(plot_path, res[:1], rs.target.size, unit, title, o.dpi)
        elif o.figure == "seeds":
            plots.plot_seeds(plot_path, res[:1], unit, title, o.dpi)
        elif o.figure == "histogram":
            plots.plot_histogram(plot_path, res, unit, title, o.bins, o.dpi)
        elif o.figure == "frame":
            _frame(exp, spec, kp, plot_path)
        else:
            plots.plot_run(plot_path, res, rs.target.size, unit, title, None, o.dpi)
    if animate is not None:
        from ggc.sim.kinematic.animation import write_animation

        write_animation(animate, rs, n, spec.params, exp.seed, kp, exp.engine)
    s = summarize(res)
    mean = "-" if s.mean is None else f"{s.mean:.6g}"
    return f"{exp.name}: {s.completed}/{s.trials} trials completed; mean time {mean} {unit}"


def _frame(exp: Experiment, spec: Any, kp: KinematicParams | None, plot_path: str) -> None:
    """``figure = "frame"``: re-run the trials with the recorder and draw one moment: the last
    frame of the first trial, or the moment with the most structures at once among all trials
    (the first such trial and moment)."""
    from ggc.plotting import pyplot, save_figure
    from ggc.sim.kinematic.animation import draw_frame, record_trial

    best: tuple[int, int, Any] | None = None
    seeds = range(exp.seed, exp.seed + (exp.trials if exp.outputs.frame == "most-structures" else 1))
    for seed in seeds:
        _, rec = record_trial(spec.ruleset, spec.n_modules, spec.params, seed, cap=exp.outputs.frame_cap,
                              kparams=kp, engine=exp.engine)
        if exp.outputs.frame == "last":
            best = (0, len(rec.frames) - 1, rec)
            break
        # A module's fourth value is its colour: 0-4 a behaviour, from 5 on its structure's.
        counts = [sum(1 for c in {int(f[4 * i + 3]) for i in range(rec.n)} if c >= 5) for f in rec.frames]
        k = max(range(len(counts)), key=lambda j: counts[j])
        if best is None or counts[k] > best[0]:
            best = (counts[k], k, rec)
    assert best is not None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 5.3))
    draw_frame(ax, best[2], best[1])
    save_figure(fig, plot_path, exp.outputs.dpi)
    plt.close(fig)


def _panel_path(path: str, key: str, value: float) -> str:
    stem, ext = os.path.splitext(path)
    return f"{stem}-{key}{value:g}{ext}"


def _panels(exp: Experiment, rs: RuleSet, n: int, kp: KinematicParams | None, unit: str, record: dict[str, Any],
            results_path: str, plot_path: str | None, jobs: int, progress: ProgressFactory | None,
            resume: bool, each: ProgressFactory | None = None) -> str:
    """``[panels]``: the run once per value of one ASA parameter, each into its own results file
    (``RESULTS-KEYVALUE.json``), drawn side by side: every trial's seeds over time, the first
    in colour."""
    from ggc.plotting import pyplot, save_figure
    from ggc.sim.metrics import summarize
    from ggc.sim.results import RunSpec

    assert exp.panels is not None
    key, values = exp.panels
    plt = pyplot()
    fig, axes = plt.subplots(1, len(values), figsize=(4.5 * len(values), 3.4), sharey=True, squeeze=False)
    parts = []
    for ax, v in zip(axes[0], values):
        asa = dataclasses.replace(exp.asa if exp.asa is not None else ASAParams(msi=v), **{key: v})
        spec = RunSpec(rs, exp.engine, n, SimParams(max_time=exp.max_time, asa=asa, sample_cap=exp.sample_cap),
                       exp.seed, exp.trials, kp)
        path = _panel_path(results_path, key, v)
        res = _journaled_trials(spec, jobs, progress(f"{exp.name} {key} {v:g}") if progress is not None else None,
                                run_journal(path), resume, each)
        write_output(path, sim_results.convert(spec, res, source=os.path.basename(exp.input),
                                               series=exp.outputs.series, record=record))
        os.unlink(run_journal(path))
        for i, r in enumerate(res):
            ax.plot(r.series.time, r.series.seeds, drawstyle="steps-post", lw=1.2 if i == 0 else 0.6,
                    color="C1" if i == 0 else "0.5", alpha=1.0 if i == 0 else 0.4)
        ax.set_title(f"{key.upper() if key == 'msi' else key} {v:g}" + (" s" if unit == "seconds" and key == "msi" else ""))
        ax.set_xlabel(f"time ({'s' if unit == 'seconds' else unit})")
        s = summarize(res)
        peaks = [max(r.series.seeds) for r in res]
        parts.append(f"{key} {v:g}: {s.completed}/{s.trials} completed, peak seeds mean "
                     f"{sum(peaks) / len(peaks):.2f} (max {max(peaks)})")
    axes[0][0].set_ylabel("number of seeds")
    axes[0][0].yaxis.get_major_locator().set_params(integer=True)
    fig.suptitle(exp.outputs.title or f"{exp.name}: seeds over time, {rs.target.name}, {n} modules")
    if plot_path is not None:
        save_figure(fig, plot_path, exp.outputs.dpi)
    plt.close(fig)
    return f"{exp.name}: " + "; ".join(parts)


def _layout(exp: Experiment, source: Any, results_path: str, plot_path: str | None) -> str:
    """``kind = "layout"``: ``ggc layout`` of the input's target; the layout JSON and its SVG."""
    from ggc.emit import layout_json, layout_svg
    from ggc.pipeline import LayoutSettings, lay_out, layout_problem, read_input

    assert exp.layout is not None
    settings = LayoutSettings(exp.layout.timeout, exp.layout.optimise_time, exp.layout.rotate, exp.layout.orient)
    layout = lay_out(layout_problem(exp.input_as_written, read_input(source, exp.target), settings), settings)
    write_output(results_path, layout_json.convert(layout))
    if plot_path is not None:
        write_output(plot_path, layout_svg.convert(layout))
    return (f"{exp.name}: target {layout.target}, {len(layout.modules)} modules in a "
            f"{layout.width}×{layout.height} box{'' if layout.optimal else ' (not proved minimal)'}")


def _analyze(exp: Experiment, source: Any, results_path: str, plot_path: str | None,
             progress: ProgressFactory | None) -> str:
    """``kind = "analyze"``: ``ggc analyze`` of the input; the ggc-analyze/1 report and the
    completion curve or the expected time against FRR."""
    from ggc.analyze.optimise import frr_scan, optimise_frr
    from ggc.analyze.report import AnalysisReport
    from ggc.analyze.solve import analyse
    from ggc.emit import analyze_json
    from ggc.model.chain import ChainTooLarge, build_chain
    from ggc.pipeline import load

    a = exp.analysis
    assert a is not None
    rs = load(source, exp.target).ruleset
    n = a.modules if a.modules is not None else (rs.modules or rs.target.size)
    try:
        chain = build_chain(rs, int(n), a.semantics, a.max_states)
    except ChainTooLarge as exc:
        raise GgcError(Diagnostic(f"[analysis] N = {n}: {exc}; raise max_states or use fewer modules",
                                  BAD_EXPERIMENT, path=exp.path)) from None
    frr, optimum, scan = exp.frr, None, None
    try:
        stages = None if progress is None else (lambda label: progress(f"{exp.name}: {label}"))
        if a.optimise:
            optimum = optimise_frr(chain, *(a.frr_range or (1, 40)), solver=a.solver,
                                   progress=None if stages is None else stages("FRR scan"))
            if optimum.real is not None:
                frr = optimum.real
        elif a.frr_range is not None:
            scan = tuple(frr_scan(chain, list(range(a.frr_range[0], a.frr_range[1] + 1)), a.solver,
                                  None if stages is None else stages("FRR scan")))
        res = analyse(chain, frr, a.curve_points, a.horizon, a.solver, stages)
    except ArithmeticError as exc:  # WeightsOverflow is one
        raise GgcError(Diagnostic(f"N = {chain.modules}: {chain.n_states:,} states: the solver failed ({exc})",
                                  SOLVER_FAILED, path=exp.path)) from None
    shown = frr if frr is not None else rs.frr
    report = AnalysisReport(exp.input_as_written, rs, a.semantics, chain.modules, chain.n_states, chain.time_unit,
                            shown, res, optimum, a.frr_range or (1, 40) if a.optimise else None, scan)
    write_output(results_path, analyze_json.convert(report))
    if plot_path is not None:
        from ggc.analyze.plots import plot_curve, plot_frr

        title = f"{rs.target.name}: {a.semantics}, N = {chain.modules}"
        if exp.outputs.figure == "frr":
            points = list(optimum.scan) if optimum is not None else list(scan or ())
            best = (optimum.real, optimum.real_time) if optimum is not None and optimum.real is not None else None
            plot_frr(plot_path, points, chain.time_unit, exp.outputs.title or title + " (exact)", best,
                     exp.outputs.dpi)
        elif res.curve_times:
            plot_curve(plot_path, res.curve_times, res.curve_probability, chain.time_unit,
                       exp.outputs.title or title + f", FRR {shown:g}",
                       res.expected if math.isfinite(res.expected) else None, exp.outputs.dpi)
    expected = f"{res.expected:.6g}" if math.isfinite(res.expected) else "infinite"
    return f"{exp.name}: N = {chain.modules}, {chain.n_states:,} states, FRR {shown:g}: expected time {expected} {chain.time_unit}"


def _sweep(exp: Experiment, rs: RuleSet, n: int, kp: KinematicParams | None, unit: str, results_path: str,
           plot_path: str | None, jobs: int, progress: Any, resume: bool,
           each: ProgressFactory | None = None) -> str:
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
                       journal=journal, resume=resume, kinematic=kp, each=each)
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
