"""Running K trials (in parallel when asked), and reading the results file, format ``ggc-sim/1``
(its writer is :mod:`ggc.emit.sim_results`).

Trial ``i`` of a run with ``--seed S`` has seed ``S + i``, so ``--seed S+i --trials 1``
re-runs it alone and gives the same result. The file holds no timestamps or host names:
the same command gives a byte-identical file.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import BAD_FORMAT, BAD_JSON, FILE_NOT_FOUND
from ggc.progress import Progress, ProgressFactory
from ggc.rules.ir import RuleSet
from ggc.sim.engine import get_engine
from ggc.sim.kinematic.params import FIRMWARE_ENGINES, KinematicParams
from ggc.sim.metrics import Series, TrialResult
from ggc.sim.params import DEFAULT_MAX_TIME, SimParams, check_trials

__all__ = ["FORMAT", "RunSpec", "Trial", "run_trial", "run_trials", "worker_setup", "controller_record", "load_results", "trial_from_json", "reproducibility",
           "KEY_DEPENDENCIES"]

FORMAT = "ggc-sim/1"


@dataclass(frozen=True, slots=True)
class RunSpec:
    """Everything that determines a run's results."""

    ruleset: RuleSet
    engine: str
    n_modules: int
    params: SimParams
    seed: int
    trials: int
    #: The kinematic world's parameters, for a kinematic engine (None: the engine's own).
    kinematic: KinematicParams | None = None

    @property
    def max_time(self) -> float | None:
        """The time limit in force (None: an engine of its own default, unknown here)."""
        if self.params.max_time is not None:
            return self.params.max_time
        return DEFAULT_MAX_TIME.get(self.engine)


@dataclass(frozen=True, slots=True)
class Trial:
    """One seeded trial of an engine: the unit of work sent to worker processes."""

    ruleset: RuleSet
    engine: str
    n_modules: int
    params: SimParams
    seed: int
    #: The kinematic world's parameters (None: the engine's own).
    kinematic: KinematicParams | None = None


def load_kernel_before_workers(trials: Sequence[Trial]) -> None:
    """Load (or build) the C kernel and the module controllers of the firmware world in this
    process before worker processes start, when a trial needs them: forked workers inherit
    them, and a bad ``CC``, a missing compiler or the fallback to the Python kernel is reported
    once, not once per worker."""
    engines = {t.engine for t in trials if not t.params.python_kernel}
    if any(getattr(get_engine(name), "uses_kernel", False) for name in engines):
        from ggc.sim.kernel import load

        load()
    firmware = {t.ruleset: None for t in trials if t.engine in FIRMWARE_ENGINES}
    if firmware:
        from ggc.sim.kinematic.engine import firmware_controller

        for rs in firmware:
            firmware_controller(rs)


def worker_setup() -> tuple[Any, tuple[Any, ...]]:
    """The ``initializer`` and ``initargs`` of a pool of trial workers: a spawned worker (macOS,
    Windows) gets the firmware source and ``--firmware`` folders of this process (forked ones
    inherit them anyway)."""
    kinematic = sys.modules.get("ggc.sim.kinematic.engine")
    if kinematic is None:
        return None, ()
    return kinematic.init_worker, (kinematic.firmware_source(), kinematic.firmware_folders())


def run_trial(trial: Trial, progress: Progress | None = None) -> TrialResult:
    """The result of ``trial``, a pure function of it. (A module-level function, so that worker
    processes and Dask can unpickle it.) ``progress`` follows the trial itself where its
    engine reports it (the kinematic worlds' time); it never changes the result."""
    if trial.kinematic is not None:
        from ggc.sim.kinematic.engine import KinematicEngine

        engine: Any = KinematicEngine(trial.kinematic, trial.engine)
    else:
        engine = get_engine(trial.engine)
    if progress is not None and getattr(engine, "reports_world_time", False):
        return engine.run(trial.ruleset, trial.n_modules, trial.params, trial.seed,  # type: ignore[no-any-return]
                          progress=progress)
    return engine.run(trial.ruleset, trial.n_modules, trial.params, trial.seed)  # type: ignore[no-any-return]


def run_trials(spec: RunSpec, jobs: int = 1, progress: Progress | None = None,
               each: ProgressFactory | None = None) -> list[TrialResult]:
    """The trials of ``spec`` in seed order; ``jobs`` > 1 runs them in worker processes
    (the results do not depend on ``jobs``). ``progress(done, total)`` is called as each trial
    finishes, in the order they finish; with one job, ``each`` gives every trial a stage of its
    own (``seed S: world time``) where the engine reports its progress within a trial."""
    check_trials(spec.trials, spec.n_modules)
    work = [Trial(spec.ruleset, spec.engine, spec.n_modules, spec.params, spec.seed + i, spec.kinematic)
            for i in range(spec.trials)]
    out: list[TrialResult] = []
    if jobs <= 1 or spec.trials <= 1:
        for i, w in enumerate(work):
            out.append(run_trial(w, None if each is None else each(f"seed {w.seed}: world time")))
            if progress is not None:
                progress(i + 1, spec.trials)
        return out
    import multiprocessing

    load_kernel_before_workers(work)
    ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    results: dict[int, TrialResult] = {}
    init, initargs = worker_setup()
    with ProcessPoolExecutor(max_workers=min(jobs, len(work)), mp_context=ctx, initializer=init,
                             initargs=initargs) as pool:
        futures = {pool.submit(run_trial, w): i for i, w in enumerate(work)}
        try:
            for f in as_completed(futures):
                results[futures[f]] = f.result()
                if progress is not None:
                    progress(len(results), spec.trials)
        except BaseException:  # interrupted: wait for the running trials only, not the queued
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return [results[i] for i in range(len(work))]


#: The packages whose versions a results file records beside ggc's and Python's.
KEY_DEPENDENCIES = ("numpy", "scipy", "matplotlib", "z3-solver", "lark")


def controller_record(engine: str, ruleset: RuleSet) -> dict[str, Any] | None:
    """What a results file records of the controller an engine runs: for the firmware world
    (``kinematic``) the SHA-256 of the firmware files its modules run (building the controller
    if this process has not) and, when they came from ``--firmware DIR``, the folder; None for
    every other engine."""
    if engine not in FIRMWARE_ENGINES:
        return None
    from ggc.sim.kinematic.engine import firmware_controller, firmware_folders

    out = {"decisions": "firmware", "firmware_sha256": firmware_controller(ruleset).sha256}
    folder = firmware_folders().get(ruleset)
    if folder is not None:
        out["folder"] = folder
    return out


def reproducibility(input_path: str, input_text: str, how: dict[str, Any],
                    kinematic: Any = None, controller: dict[str, Any] | None = None) -> dict[str, Any]:
    """What a results file records to be reproduced: the input's path and SHA-256, ``how`` it was
    made (a command and its arguments, or an experiment file and its SHA-256), the versions of
    ggc, Python and :data:`KEY_DEPENDENCIES`, and for a kinematic engine every field of its
    :class:`~ggc.sim.kinematic.params.KinematicParams` (but for the firmware world, which ran a
    ``controller``, the Python world's own fields, ``REFERENCE_ONLY``; for the Python world, the
    firmware world's radio, ``RADIO``), and the ``controller`` it ran
    (:func:`controller_record`). No time or host: the same run on the same installation records
    the same."""
    import dataclasses
    import hashlib
    import platform
    from importlib import metadata

    from ggc.version import __version__

    versions: dict[str, str | None] = {"ggc": __version__, "python": platform.python_version()}
    for name in KEY_DEPENDENCIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    out: dict[str, Any] = {
        "input": {"path": input_path, "sha256": hashlib.sha256(input_text.encode("utf-8")).hexdigest()},
        **how, "versions": versions}
    if kinematic is not None:
        from ggc.sim.kinematic.params import RADIO, REFERENCE_ONLY

        # The firmware world (a controller ran) has no use for the Python world's own fields,
        # nor the Python world for the radio's: recording them, at defaults never read, would
        # suggest they shaped the run.
        skip = REFERENCE_ONLY if controller is not None else RADIO
        out["kinematic"] = {f.name: getattr(kinematic, f.name) for f in dataclasses.fields(kinematic)
                            if f.name not in skip}
    if controller is not None:
        out["controller"] = controller
    return out


def trial_from_json(d: dict[str, Any]) -> TrialResult:
    """A trial as ggc-sim/1 writes it (:meth:`TrialResult.to_json`), with its series if it has
    one. KeyError, TypeError or ValueError if ``d`` is not such a trial."""
    s = d.get("series")
    series = Series((), (), (), ()) if s is None else Series(
        tuple(float(t) for t in s["time"]), tuple(int(x) for x in s["largest"]),
        tuple(int(x) for x in s["seeds"]),
        tuple(tuple((int(a), int(b)) for a, b in h) for h in s["histogram"]))
    return TrialResult(seed=int(d["seed"]), completed=bool(d["completed"]),
                       time=None if d["time"] is None else float(d["time"]),
                       end_time=float(d["end_time"]), steps=int(d["steps"]),
                       applications={str(k): int(v) for k, v in d["applications"].items()},
                       messages_sent=int(d["messages"]["sent"]),
                       messages_received=int(d["messages"]["received"]),
                       series=series)


def load_results(path: str) -> dict[str, Any]:
    """Read a ggc-sim/1 file (GgcError if it is not one)."""
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except FileNotFoundError:
        raise GgcError(Diagnostic(f"cannot read '{path}': no such file", FILE_NOT_FOUND, path=path)) from None
    except (OSError, ValueError, RecursionError) as exc:  # JSONDecodeError is a ValueError
        raise GgcError(Diagnostic(f"cannot read '{path}': {exc}", BAD_JSON, path=path)) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise GgcError(Diagnostic(f"'{path}' is not a {FORMAT} results file", BAD_FORMAT, path=path))
    return doc
