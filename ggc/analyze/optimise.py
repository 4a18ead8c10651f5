"""The FRR that minimises the expected assembly time: an integer scan, then a bounded scalar
minimisation of the real-valued FRR around the best integer."""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import minimize_scalar  # type: ignore[import-untyped]

from ggc.analyze.solve import expected_time
from ggc.model.chain import Chain
from ggc.progress import Progress

__all__ = ["FrrOptimum", "optimise_frr", "frr_scan"]


@dataclass(frozen=True, slots=True)
class FrrOptimum:
    """The best integer FRR and the best real FRR, with the scanned curve."""

    integer: int | None
    integer_time: float
    real: float | None
    real_time: float
    scan: tuple[tuple[int, float], ...]


def frr_scan(chain: Chain, frrs: list[int] | list[float], solver: str = "auto",
             progress: Progress | None = None) -> list[tuple[float, float]]:
    """The exact expected time at each FRR (``progress(done, total)`` after each)."""
    out: list[tuple[float, float]] = []
    for f in frrs:
        out.append((f, expected_time(chain, chain.weights(f), solver)))
        if progress is not None:
            progress(len(out), len(frrs))
    return out


def optimise_frr(chain: Chain, lo: int = 1, hi: int = 40, xatol: float = 1e-3,
                 solver: str = "auto", progress: Progress | None = None) -> FrrOptimum:
    """The FRR in [lo, hi] minimising the expected time of ``chain``.

    The integer optimum comes from evaluating every integer; the real one from a bounded
    Brent search on [best − 1, best + 1] (clipped to [lo, hi]), which assumes the expected
    time is unimodal there (it is on every grammar in grammars/: docs/analyze.md).
    A chain that cannot complete at any FRR gives ``None`` optima and infinite times.
    ``progress(done, total)`` follows the integer scan.
    """
    if lo < 1 or hi < lo:
        raise ValueError(f"need 1 <= lo <= hi, not {lo}..{hi}")
    scan = [(int(f), t) for f, t in frr_scan(chain, list(range(lo, hi + 1)), solver, progress)]
    best_f, best_t = min(scan, key=lambda x: (x[1], x[0]))
    if not math.isfinite(best_t):
        return FrrOptimum(None, math.inf, None, math.inf, tuple(scan))
    a, b = max(float(lo), best_f - 1.0), min(float(hi), best_f + 1.0)
    if a == b:
        return FrrOptimum(best_f, best_t, float(best_f), best_t, tuple(scan))
    res = minimize_scalar(lambda x: expected_time(chain, chain.weights(float(x)), solver), bounds=(a, b),
                          method="bounded", options={"xatol": xatol})
    real, real_t = float(res.x), float(res.fun)
    if real_t > best_t:  # Brent stopped short: the integer is at least as good
        real, real_t = float(best_f), best_t
    return FrrOptimum(best_f, best_t, real, real_t, tuple(scan))
