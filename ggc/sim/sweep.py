"""Sweeps: a grid over FRR / MSI / MPP / Psplit / N with K trials per point, on local cores
or on an existing Dask cluster, written as a tidy CSV (one row per trial).

Trial ``i`` of every grid point has seed ``seed + i``: points are compared on common random
numbers, and any trial can be re-run alone with ``ggc simulate``.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import BAD_FORMAT, DASK_MISSING, DASK_UNREACHABLE, OUTPUT_UNWRITABLE, SWEEP_JOURNAL
from ggc.progress import Progress, ProgressFactory
from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.metrics import TrialResult, summarize
from ggc.sim.params import SimParams, check_trials
from ggc.sim.results import Trial, load_kernel_before_workers, run_trial, trial_from_json, worker_setup

if TYPE_CHECKING:  # (ggc.sim.estimates loads numpy)
    from ggc.sim.estimates import Observation

__all__ = ["Grid", "SweepPoint", "run_sweep", "tidy_csv", "summary_rows", "PARAMETERS", "journal_path",
           "JOURNAL_FORMAT", "observations", "read_tidy_csv"]

#: Seconds to wait for a Dask scheduler to answer before giving up on it.
DASK_CONNECT_TIMEOUT = 20.0

#: Sweepable parameters, in CSV column order.
PARAMETERS = ("frr", "modules", "msi", "mpp", "psplit")


@dataclass(frozen=True, slots=True)
class Grid:
    """Values per parameter; ``msi`` None means no ASA at that point."""

    frr: tuple[float, ...]
    modules: tuple[int, ...]
    msi: tuple[float | None, ...] = (None,)
    mpp: tuple[float, ...] = (1.0,)
    psplit: tuple[float, ...] = (0.0,)

    def points(self) -> list[dict[str, Any]]:
        out = []
        for frr, n, msi, mpp, ps in itertools.product(self.frr, self.modules, self.msi, self.mpp, self.psplit):
            out.append({"frr": frr, "modules": n, "msi": msi, "mpp": mpp, "psplit": ps})
        return out

    def varied(self) -> list[str]:
        return [p for p in PARAMETERS if len(getattr(self, p)) > 1]


@dataclass(frozen=True, slots=True)
class SweepPoint:
    point: dict[str, Any]
    trials: tuple[TrialResult, ...]


def _params(point: dict[str, Any], max_time: float | None) -> SimParams:
    asa = None
    if point["msi"] is not None:
        asa = ASAParams(msi=float(point["msi"]), mpp=float(point["mpp"]), psplit=float(point["psplit"]))
    return SimParams(max_time=max_time, asa=asa, sample_cap=8)


def _dask_trial(trial: Trial, init: Any, initargs: tuple[Any, ...]) -> TrialResult:
    """:func:`run_trial` on a Dask worker, set up first as a pool's worker is
    (:func:`~ggc.sim.results.worker_setup`)."""
    if init is not None:
        init(*initargs)
    return run_trial(trial)


def _dask_client(address: str) -> Any:
    """A client of the Dask scheduler at ``address``, or a GgcError that says what to do."""
    try:
        import distributed
    except ImportError:
        raise GgcError(Diagnostic(
            "--dask needs the 'distributed' package, which is not installed", DASK_MISSING,
            hint="pip install 'ggc-robotics[dask]', or run on local cores with --jobs N")) from None
    client_cls: Any = distributed.Client  # untyped package
    try:
        return client_cls(address, set_as_default=False, timeout=DASK_CONNECT_TIMEOUT)
    except Exception as exc:  # whatever fails here, there is no scheduler to use
        # (seen: refused or timed-out connections, a malformed address, and a server on the port
        # that is not Dask's, whose reply distributed reads as a length of exabytes).
        text = str(exc).strip()
        reason = f"{type(exc).__name__}: {text.splitlines()[0][:200]}" if text else type(exc).__name__
        raise GgcError(Diagnostic(
            f"no Dask scheduler answers at {address!r} ({reason})",
            DASK_UNREACHABLE,
            hint="start one with 'dask scheduler' and pass its address (tcp://host:8786), "
                 "or run on local cores with --jobs N")) from None


#: The format of a sweep's journal, ``OUT.partial``: a header line, then one finished trial a line.
JOURNAL_FORMAT = "ggc-sweep-journal/1"


def journal_path(out: str) -> str:
    """Where the sweep writing ``out`` keeps its finished trials until it is done."""
    return out + ".partial"


def rules_identity(rs: RuleSet) -> tuple[Any, ...]:
    """What trials of ``rs`` depend on: the target, the free label and the rules without their
    provenance, whose source spans name the input's path (the same rules read from a moved or
    renamed file give the same trials)."""
    rules = tuple((r.id, r.kind.value, r.lhs, r.rhs, r.weight, r.reverse_of, r.irreversible, r.ports)
                  for r in rs.rules)
    return (rs.target, rules, rs.free_label)


def _sweep_key(rs: RuleSet, engine: str, grid: Grid, trials: int, seed: int,
               max_time: float | None, kinematic: KinematicParams | None = None) -> str:
    """What a journal's trials depend on: a journal is resumed only by the same sweep."""
    what = repr(rules_identity(rs) + (engine, grid, trials, seed, max_time)
                + (() if kinematic is None else (kinematic,)))
    return hashlib.sha256(what.encode("utf-8")).hexdigest()


def read_journal(path: str, fmt: str, field: str, key: str, total: int,
                 decode: Callable[[Any], TrialResult], what: str = "sweep") -> dict[int, TrialResult]:
    """The finished trials (by index below ``total``, each ``decode``d) of the journal at
    ``path`` whose header has format ``fmt`` and ``key`` in ``field``; GgcError if it is another
    ``what``'s (a sweep's, a run's) or not a journal. A last line cut short by an interruption
    ends the reading: everything before it is whole."""
    done: dict[int, TrialResult] = {}
    try:
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
        head = json.loads(lines[0]) if lines else {}
        if not isinstance(head, dict) or head.get("format") != fmt or head.get(field) != key:
            raise GgcError(Diagnostic(
                f"'{path}' holds the trials of another {what} ({JOURNAL_DIFFERS[what]})", SWEEP_JOURNAL,
                path=path, hint=f"rerun exactly the {'command' if what == 'sweep' else 'experiment'} that "
                                "was interrupted, or delete the file"))
        for line in lines[1:]:
            try:
                entry = json.loads(line)
                i = int(entry["i"])
                if 0 <= i < total:
                    done[i] = decode(entry["trial"])
            except (ValueError, KeyError, TypeError, AttributeError):
                break
    except OSError as exc:
        raise GgcError(Diagnostic(f"cannot read '{path}': {exc.strerror or exc}", SWEEP_JOURNAL,
                                  path=path)) from None
    except (ValueError, AttributeError):
        raise GgcError(Diagnostic(f"'{path}' is not a {what} journal", SWEEP_JOURNAL, path=path,
                                  hint=f"delete it to start the {what} afresh")) from None
    return done


#: What differs when a journal is another sweep's or run's (the diagnostic's words).
JOURNAL_DIFFERS = {"sweep": "other input, grid, trials, seed or limits",
                   "run": "other input, trials, seed or parameters"}


def run_sweep(rs: RuleSet, engine: str, grid: Grid, trials: int, seed: int, max_time: float | None,
              jobs: int = 1, dask: str | None = None,
              progress: Progress | None = None, journal: str | None = None,
              resume: bool = False, kinematic: KinematicParams | None = None,
              each: ProgressFactory | None = None) -> list[SweepPoint]:
    """Run every grid point's trials; the result does not depend on ``jobs`` or ``dask``.
    ``progress(done, total)`` follows the trials as they finish; with one job, ``each`` gives
    every trial a stage of its own (``trial K/TOTAL, seed S: world time``) where the engine
    reports its progress within a trial (the kinematic worlds).

    With a ``journal`` path every finished trial is appended to it as it finishes, so an
    interrupted sweep loses nothing finished: run again with ``resume`` and only the missing
    trials run (the result is the same as an uninterrupted sweep's). Without ``resume`` an
    existing journal is an error, so that nothing finished is thrown away unasked. The caller
    removes the journal once it has written the results."""
    points = grid.points()
    check_trials(trials * len(points), max(int(p["modules"]) for p in points))
    work = []
    for p in points:
        prs = rs.reweighed(p["frr"])
        params = _params(p, max_time)
        for i in range(trials):
            work.append(Trial(prs, engine, int(p["modules"]), params, seed + i, kinematic))
    total = len(work)
    done: dict[int, TrialResult] = {}
    log: Any = None
    if journal is not None:
        key = _sweep_key(rs, engine, grid, trials, seed, max_time, kinematic)
        exists = os.path.exists(journal)
        if exists and not resume:
            raise GgcError(Diagnostic(
                f"'{journal}' holds the finished trials of an interrupted sweep", SWEEP_JOURNAL,
                path=journal, hint="add --resume to finish that sweep, or delete the file to start "
                                   "afresh"))
        if exists:
            done = read_journal(journal, JOURNAL_FORMAT, "sweep", key, total, trial_from_json)
        try:
            log = open(journal, "w", encoding="utf-8")  # closed in the finally below
            log.write(json.dumps({"format": JOURNAL_FORMAT, "sweep": key}) + "\n")
            for i in sorted(done):
                log.write(json.dumps({"i": i, "trial": done[i].to_json(False)}) + "\n")
            log.flush()
        except OSError as exc:
            raise GgcError(Diagnostic(f"cannot write '{journal}': {exc.strerror or exc}",
                                      OUTPUT_UNWRITABLE, path=journal)) from None
    results: dict[int, TrialResult] = dict(done)
    todo = [i for i in range(total) if i not in done]

    def finished(i: int, r: TrialResult) -> None:
        results[i] = r
        if log is not None:
            try:
                log.write(json.dumps({"i": i, "trial": r.to_json(False)}) + "\n")
                log.flush()
            except OSError as exc:
                raise GgcError(Diagnostic(f"cannot write '{journal}': {exc.strerror or exc}",
                                          OUTPUT_UNWRITABLE, path=journal)) from None
        if progress is not None:
            progress(len(results), total)

    try:
        if not todo:
            pass
        elif dask is not None:
            with _dask_client(dask) as client:  # (a GgcError first if distributed is missing)
                import distributed

                dask_as_completed: Any = distributed.as_completed  # untyped package
                # A Dask worker is a process of its own (started before this one installed the
                # kinematic engine's firmware source): each task carries the source.
                init, initargs = worker_setup()
                futures = client.map(_dask_trial, [work[i] for i in todo], init=init, initargs=initargs,
                                     pure=False)
                index = {f.key: i for f, i in zip(futures, todo)}
                # As each trial finishes, not all at the end: the journal and the progress follow.
                for f, r in dask_as_completed(futures, with_results=True, loop=client.loop):
                    finished(index[f.key], r)
        elif jobs <= 1:
            for i in todo:
                if each is None:
                    finished(i, run_trial(work[i]))
                else:
                    finished(i, run_trial(work[i], each(f"trial {i + 1}/{total}, seed {work[i].seed}: world time")))
        else:
            import multiprocessing

            load_kernel_before_workers([work[i] for i in todo])
            ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
            init, initargs = worker_setup()
            with ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=ctx, initializer=init,
                                     initargs=initargs) as pool:
                pending = {pool.submit(run_trial, work[i]): i for i in todo}
                try:
                    for f in as_completed(pending):
                        finished(pending[f], f.result())
                except BaseException:  # interrupted: wait for the running trials, not the queued
                    pool.shutdown(wait=False, cancel_futures=True)
                    raise
    finally:
        if log is not None:
            log.close()
    ordered = [results[i] for i in range(total)]
    return [SweepPoint(p, tuple(ordered[k * trials:(k + 1) * trials])) for k, p in enumerate(points)]


def _fmt(x: Any) -> str:
    if x is None:
        return ""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        if math.isfinite(x) and x.is_integer() and abs(x) < 2**53:
            return str(int(x))
        return repr(x)
    return str(x)


def tidy_csv(points: Sequence[SweepPoint], engine: str) -> str:
    """One row per trial: engine, the parameters, seed, completed, time, steps."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["engine", *PARAMETERS, "seed", "completed", "time", "end_time", "steps",
                "messages_sent", "messages_received"])
    for sp in points:
        for t in sp.trials:
            w.writerow([engine, *(_fmt(sp.point[p]) for p in PARAMETERS), t.seed, _fmt(t.completed),
                        _fmt(t.time), _fmt(t.end_time), t.steps, t.messages_sent, t.messages_received])
    return buf.getvalue()


def summary_rows(points: Sequence[SweepPoint]) -> list[dict[str, Any]]:
    rows = []
    for sp in points:
        s = summarize(sp.trials)
        rows.append({**sp.point, "mean": s.mean, "std": s.std, "yield": s.yield_, "median": s.median,
                     "trials": s.trials, "completed": s.completed})
    return rows


def observations(points: Sequence[SweepPoint]) -> list[tuple[dict[str, Any], list[Observation]]]:
    """Each grid point with its trials' observations (:func:`ggc.sim.plots.observations`), as
    :func:`ggc.sim.plots.plot_sweep` takes them."""
    return [(sp.point, [(t.time if t.completed and t.time is not None else t.end_time, t.completed)
                        for t in sp.trials]) for sp in points]


def read_tidy_csv(path: str) -> tuple[str, list[tuple[dict[str, Any], list[Observation]]]]:
    """The engine and the grid points with their observations of a sweep's tidy CSV (as
    :func:`tidy_csv` writes it); GgcError if the file is not one."""
    from ggc.inputs import read_source

    text = read_source(path).text
    rows = list(csv.DictReader(io.StringIO(text)))
    need = {"engine", *PARAMETERS, "completed", "time", "end_time"}
    if not rows or not need <= set(rows[0]):
        raise GgcError(Diagnostic(f"'{path}' is not a ggc sweep CSV (it needs the columns "
                                  f"{', '.join(sorted(need))})", BAD_FORMAT, path=path))
    points: dict[tuple[Any, ...], tuple[dict[str, Any], list[Observation]]] = {}
    try:
        for r in rows:
            point = {"frr": float(r["frr"]), "modules": int(r["modules"]),
                     "msi": float(r["msi"]) if r["msi"] else None, "mpp": float(r["mpp"]),
                     "psplit": float(r["psplit"])}
            done = r["completed"] == "true"
            obs = (float(r["time"]) if done else float(r["end_time"]), done)
            points.setdefault(tuple(point.values()), (point, []))[1].append(obs)
    except (ValueError, TypeError):
        raise GgcError(Diagnostic(f"'{path}' is not a ggc sweep CSV (a value is not a number)",
                                  BAD_FORMAT, path=path)) from None
    return rows[0]["engine"], list(points.values())
