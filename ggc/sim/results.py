"""Running K trials (in parallel when asked), and reading the results file, format ``ggc-sim/1``
(its writer is :mod:`ggc.emit.sim_results`).

Trial ``i`` of a run with ``--seed S`` has seed ``S + i``, so ``--seed S+i --trials 1``
re-runs it alone and gives the same result. The file holds no timestamps or host names:
the same command gives a byte-identical file.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import BAD_FORMAT, BAD_JSON, FILE_NOT_FOUND
from ggc.rules.ir import RuleSet
from ggc.sim.engine import get_engine
from ggc.sim.metrics import TrialResult
from ggc.sim.params import DEFAULT_MAX_TIME, SimParams

__all__ = ["FORMAT", "RunSpec", "Trial", "run_trial", "run_trials", "load_results", "ProgressBar"]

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


def load_kernel_before_workers(trials: Sequence[Trial]) -> None:
    """Load (or build) the C kernel in this process before worker processes start, when a trial
    needs it: forked workers inherit it, and a bad ``CC`` or the fallback to the Python kernel
    is reported once, not once per worker."""
    engines = {t.engine for t in trials if not t.params.python_kernel}
    if any(getattr(get_engine(name), "uses_kernel", False) for name in engines):
        from ggc.sim.kernel import load

        load()


def run_trial(trial: Trial) -> TrialResult:
    """The result of ``trial``, a pure function of it. (A module-level function, so that worker
    processes and Dask can unpickle it.)"""
    return get_engine(trial.engine).run(trial.ruleset, trial.n_modules, trial.params, trial.seed)


def run_trials(spec: RunSpec, jobs: int = 1,
               progress: Callable[[int, int], None] | None = None) -> list[TrialResult]:
    """The trials of ``spec`` in seed order; ``jobs`` > 1 runs them in worker processes
    (the results do not depend on ``jobs``)."""
    work = [Trial(spec.ruleset, spec.engine, spec.n_modules, spec.params, spec.seed + i)
            for i in range(spec.trials)]
    out: list[TrialResult] = []
    if jobs <= 1 or spec.trials <= 1:
        for i, w in enumerate(work):
            out.append(run_trial(w))
            if progress is not None:
                progress(i + 1, spec.trials)
        return out
    import multiprocessing

    load_kernel_before_workers(work)
    ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    with ProcessPoolExecutor(max_workers=min(jobs, len(work)), mp_context=ctx) as pool:
        for i, r in enumerate(pool.map(run_trial, work, chunksize=1)):
            out.append(r)
            if progress is not None:
                progress(i + 1, spec.trials)
    return out


class ProgressBar:
    """A one-line progress bar on stderr, shown only on a terminal."""

    def __init__(self, label: str, enabled: bool | None = None) -> None:
        self.label = label
        self.enabled = sys.stderr.isatty() if enabled is None else enabled

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        width = 30
        filled = width * done // max(total, 1)
        sys.stderr.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total}")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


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
