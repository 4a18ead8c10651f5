"""Sweeps: a grid over FRR / MSI / MPP / Psplit / N with K trials per point, on local cores
or on an existing Dask cluster, written as a tidy CSV (one row per trial).

Trial ``i`` of every grid point has seed ``seed + i``: points are compared on common random
numbers, and any trial can be re-run alone with ``ggc simulate``.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import DASK_MISSING, DASK_UNREACHABLE
from ggc.rules.ir import RuleSet
from ggc.sim.asa import ASAParams
from ggc.sim.metrics import TrialResult, summarize
from ggc.sim.params import SimParams
from ggc.sim.results import Trial, load_kernel_before_workers, run_trial

__all__ = ["Grid", "SweepPoint", "run_sweep", "tidy_csv", "summary_rows", "PARAMETERS"]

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


def run_sweep(rs: RuleSet, engine: str, grid: Grid, trials: int, seed: int, max_time: float | None,
              jobs: int = 1, dask: str | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[SweepPoint]:
    """Run every grid point's trials; the result does not depend on ``jobs`` or ``dask``."""
    points = grid.points()
    work = []
    for p in points:
        prs = rs.reweighed(p["frr"])
        params = _params(p, max_time)
        for i in range(trials):
            work.append(Trial(prs, engine, int(p["modules"]), params, seed + i))
    total = len(work)
    results: list[TrialResult] = []
    if dask is not None:
        with _dask_client(dask) as client:
            futures = client.map(run_trial, work, pure=False)
            for i, r in enumerate(client.gather(futures)):
                results.append(r)
                if progress is not None:
                    progress(i + 1, total)
    elif jobs <= 1:
        for i, w in enumerate(work):
            results.append(run_trial(w))
            if progress is not None:
                progress(i + 1, total)
    else:
        import multiprocessing

        load_kernel_before_workers(work)
        ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
        with ProcessPoolExecutor(max_workers=min(jobs, len(work)), mp_context=ctx) as pool:
            for i, r in enumerate(pool.map(run_trial, work, chunksize=1)):
                results.append(r)
                if progress is not None:
                    progress(i + 1, total)
    return [SweepPoint(p, tuple(results[k * trials:(k + 1) * trials])) for k, p in enumerate(points)]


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
