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
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import DASK_MISSING, DASK_UNREACHABLE, OUTPUT_UNWRITABLE, SWEEP_JOURNAL
from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.metrics import Series, TrialResult, summarize
from ggc.sim.params import SimParams
from ggc.sim.results import Trial, load_kernel_before_workers, run_trial

__all__ = ["Grid", "SweepPoint", "run_sweep", "tidy_csv", "summary_rows", "PARAMETERS", "journal_path",
           "JOURNAL_FORMAT"]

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


def _sweep_key(rs: RuleSet, engine: str, grid: Grid, trials: int, seed: int,
               max_time: float | None) -> str:
    """What a journal's trials depend on: a journal is resumed only by the same sweep."""
    what = repr((rs.target, rs.rules, rs.free_label, engine, grid, trials, seed, max_time))
    return hashlib.sha256(what.encode("utf-8")).hexdigest()


def _trial_from_json(d: dict[str, Any]) -> TrialResult:
    """A journal's trial: what the CSV and the summary use (the sampled series is not kept)."""
    return TrialResult(seed=int(d["seed"]), completed=bool(d["completed"]),
                       time=None if d["time"] is None else float(d["time"]),
                       end_time=float(d["end_time"]), steps=int(d["steps"]),
                       applications={str(k): int(v) for k, v in d["applications"].items()},
                       messages_sent=int(d["messages"]["sent"]),
                       messages_received=int(d["messages"]["received"]),
                       series=Series((), (), (), ()))


def _read_journal(path: str, key: str, total: int) -> dict[int, TrialResult]:
    """The finished trials of the journal at ``path`` (GgcError if it is another sweep's)."""
    done: dict[int, TrialResult] = {}
    try:
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
        head = json.loads(lines[0]) if lines else {}
        if head.get("format") != JOURNAL_FORMAT or head.get("sweep") != key:
            raise GgcError(Diagnostic(
                f"'{path}' holds the trials of another sweep (other input, grid, trials, seed or "
                "limits)", SWEEP_JOURNAL, path=path,
                hint="rerun exactly the command that was interrupted, or delete the file"))
        for line in lines[1:]:
            try:
                entry = json.loads(line)
                i = int(entry["i"])
                if 0 <= i < total:
                    done[i] = _trial_from_json(entry["trial"])
            except (ValueError, KeyError, TypeError):
                break  # a line cut short by the interruption: everything before it is whole
    except OSError as exc:
        raise GgcError(Diagnostic(f"cannot read '{path}': {exc.strerror or exc}", SWEEP_JOURNAL,
                                  path=path)) from None
    except (ValueError, AttributeError):
        raise GgcError(Diagnostic(f"'{path}' is not a sweep journal", SWEEP_JOURNAL, path=path,
                                  hint="delete it to start the sweep afresh")) from None
    return done


def run_sweep(rs: RuleSet, engine: str, grid: Grid, trials: int, seed: int, max_time: float | None,
              jobs: int = 1, dask: str | None = None,
              progress: Callable[[int, int], None] | None = None, journal: str | None = None,
              resume: bool = False) -> list[SweepPoint]:
    """Run every grid point's trials; the result does not depend on ``jobs`` or ``dask``.

    With a ``journal`` path every finished trial is appended to it as it finishes, so an
    interrupted sweep loses nothing finished: run again with ``resume`` and only the missing
    trials run (the result is the same as an uninterrupted sweep's). Without ``resume`` an
    existing journal is an error, so that nothing finished is thrown away unasked. The caller
    removes the journal once it has written the results."""
    points = grid.points()
    work = []
    for p in points:
        prs = rs.reweighed(p["frr"])
        params = _params(p, max_time)
        for i in range(trials):
            work.append(Trial(prs, engine, int(p["modules"]), params, seed + i))
    total = len(work)
    done: dict[int, TrialResult] = {}
    log: Any = None
    if journal is not None:
        key = _sweep_key(rs, engine, grid, trials, seed, max_time)
        exists = os.path.exists(journal)
        if exists and not resume:
            raise GgcError(Diagnostic(
                f"'{journal}' holds the finished trials of an interrupted sweep", SWEEP_JOURNAL,
                path=journal, hint="add --resume to finish that sweep, or delete the file to start "
                                   "afresh"))
        if exists:
            done = _read_journal(journal, key, total)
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
            with _dask_client(dask) as client:
                futures = client.map(run_trial, [work[i] for i in todo], pure=False)
                for i, r in zip(todo, client.gather(futures)):
                    finished(i, r)
        elif jobs <= 1:
            for i in todo:
                finished(i, run_trial(work[i]))
        else:
            import multiprocessing

            load_kernel_before_workers([work[i] for i in todo])
            ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
            with ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=ctx) as pool:
                for i, r in zip(todo, pool.map(run_trial, [work[i] for i in todo], chunksize=1)):
                    finished(i, r)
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
