"""Exact quantities of an absorbing chain: expected time, second moment, occupation, and the
completion-time distribution.

Let T be the transient (non-goal) states and ``A = diag(exit) − M_TT`` where ``M`` is the
off-diagonal matrix of :meth:`Chain.matrix` and ``exit`` its row sums (goal states included in
the sums). For ``thesis`` A is ``I − P_TT`` (self-loops cancel), for ``ctmc`` it is ``−Q_TT``.
Then, with one sparse LU of A:

* expected steps / time ``m = A⁻¹ 1`` (thesis: attempts, divided by N for frames);
* second moment: thesis ``A⁻¹ (2m − 1)`` (a step is one attempt), ctmc ``2 A⁻¹ m``;
* expected occupation from the all-free state ``n = A⁻ᵀ e₀`` (attempts spent, or time spent,
  in each state), so the expected applications of a rule kind are ``n · a_k`` with ``a_k`` the
  per-state weight of that kind's applications (the completing one included).

The completion curve P(T ≤ t) is uniformisation: for ``thesis`` the attempt chain is written
``P = (1 − q) I + q R`` with ``q`` the largest exit probability, so ``P^k = Σ_j Binom(k, j; q) R^j``
and one pass of vector products ``e₀ R^j`` serves every k; for ``ctmc`` the Poisson weights of
rate ``Λ t`` replace the binomial ones. Both are exact up to the truncated tail (< 1e-12).
"""

from __future__ import annotations

import math
import time
from array import array
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp  # type: ignore[import-untyped]
import scipy.sparse.linalg as spla  # type: ignore[import-untyped]
from scipy import stats

from ggc.analyze.chain import KIND_NAMES, Chain
from ggc.verify.explore import backward_reach

__all__ = ["Analysis", "analyse", "completion_curve", "expected_time", "CurveTooLong"]

F64 = npt.NDArray[np.float64]

#: Uniformisation steps the completion curve may take before giving up on exactness.
MAX_CURVE_STEPS = 2_000_000
#: L1 change of the normalised transient vector below which it counts as quasi-stationary.
QSD_TOLERANCE = 1e-10
#: Beyond this many steps a CTMC curve is integrated with an implicit (stiff) method instead.
UNIFORMISATION_BUDGET = 200_000
#: Relative and absolute tolerances of that integration.
STIFF_RTOL, STIFF_ATOL = 1e-8, 1e-11


class CurveTooLong(Exception):
    """Uniformisation would need more vector products than allowed."""


@dataclass(frozen=True, slots=True)
class Analysis:
    """The exact quantities of one chain under one weighting."""

    semantics: str
    modules: int
    frr: float | None
    states: int
    transitions: int
    #: Expected time to the first complete target (frames or time units); inf if completion
    #: is not certain.
    expected: float
    std: float
    #: Probability of ever completing from the all-free state.
    completion_probability: float
    #: Expected rule applications by kind (construct, destroy, communicate, forward, reversal).
    applications: dict[str, float]
    #: The completion curve: times and P(T <= t) at them (empty when not computed).
    curve_times: tuple[float, ...] = ()
    curve_probability: tuple[float, ...] = ()
    seconds: dict[str, float] = field(default_factory=dict)


@dataclass(slots=True)
class _System:
    transient: npt.NDArray[np.int64]
    pos: npt.NDArray[np.int64]
    a: sp.csc_matrix
    off: sp.csr_matrix
    exit: F64
    certain: bool
    reach: npt.NDArray[np.bool_]


def _system(chain: Chain, w: F64) -> _System:
    off = chain.matrix(w)
    exit_ = np.asarray(off.sum(axis=1)).ravel()
    goal = chain.goal
    transient = np.flatnonzero(~goal)
    pos = np.full(chain.n_states, -1, dtype=np.int64)
    pos[transient] = np.arange(len(transient))
    # States that can complete: backward reachability from the goals on the graph.
    coo = off.tocoo()
    rows = _reverse_rows(coo.row, coo.col, chain.n_states)
    reach = np.frombuffer(backward_reach(rows, [int(g) for g in np.flatnonzero(goal)],
                                         chain.n_states), dtype=np.uint8).astype(bool)
    certain = bool(reach.all())
    sub = off[transient][:, transient]
    a = (sp.diags(exit_[transient]) - sub).tocsc()
    return _System(transient, pos, a, off, exit_, certain, reach)


def _reverse_rows(rows: npt.NDArray[np.int32], cols: npt.NDArray[np.int32], n: int) -> tuple[array[int], array[int]]:
    """Predecessor rows (offsets, sources) in the layout of ggc.verify.explore."""
    order = np.argsort(cols, kind="stable")
    counts = np.bincount(cols, minlength=n)
    offsets = np.concatenate(([0], np.cumsum(counts)))
    return array("q", offsets.tolist()), array("i", rows[order].tolist())


#: Above this many transient states the LU's fill-in explodes on these chains; use BiCGSTAB.
DIRECT_LIMIT = 60_000


class _Iterative:
    """BiCGSTAB with a Jacobi preconditioner, behind the ``solve(b, trans)`` of a SuperLU."""

    def __init__(self, a: sp.csc_matrix) -> None:
        self.a = a.tocsr()
        self.at = a.T.tocsr()
        self.d = a.diagonal()

    def solve(self, b: F64, trans: str = "N") -> F64:
        op = self.at if trans == "T" else self.a
        m = spla.LinearOperator(op.shape, lambda v: v / self.d)
        x, info = spla.bicgstab(op, b, M=m, rtol=1e-13, atol=0.0, maxiter=100_000)
        if info != 0:
            raise ArithmeticError(f"BiCGSTAB did not converge ({info})")
        out: F64 = np.asarray(x, dtype=np.float64)
        return out


def _factor(a: sp.csc_matrix) -> spla.SuperLU | _Iterative:
    return spla.splu(a) if a.shape[0] <= DIRECT_LIMIT else _Iterative(a)


def _refined(lu: spla.SuperLU | _Iterative, a: sp.csc_matrix, b: F64, trans: str = "N", rounds: int = 3) -> F64:
    """``A x = b`` by the LU, with a few rounds of iterative refinement: at large or tiny FRR
    the chain is stiff (exit weights over many orders of magnitude) and one solve loses digits."""
    x = lu.solve(b, trans=trans)
    op = a.T if trans == "T" else a
    if isinstance(lu, _Iterative):
        rounds = 0  # already solved to a relative residual of 1e-13
    for _ in range(rounds):
        r = b - op @ x
        if not np.abs(r).max() > 1e-15 * max(float(np.abs(b).max()), 1e-300):
            break
        x = x + lu.solve(r, trans=trans)
    out: F64 = np.asarray(x, dtype=np.float64)
    return out


def expected_time(chain: Chain, w: F64) -> float:
    """The expected time to completion (frames or time units) under rule weights ``w``; inf if
    some reachable state cannot complete. The function the FRR optimiser minimises."""
    sysm = _system(chain, w)
    if not sysm.certain:
        return math.inf
    m = _refined(_factor(sysm.a), sysm.a, np.ones(len(sysm.transient)))
    scale = chain.modules if chain.semantics == "thesis" else 1
    return float(m[0]) / scale


def analyse(chain: Chain, frr: float | None = None, curve_points: int = 0,
            horizon: float | None = None) -> Analysis:
    """Expected time, standard deviation, applications by kind and (with ``curve_points`` > 0)
    the completion curve of ``chain`` with FRR ``frr`` (None: the rule set's own weights).

    The curve spans ``[0, horizon]`` (default: mean + 5 standard deviations, or until the
    probability of not having completed is below 1e-3 when the mean is infinite).
    """
    times: dict[str, float] = {"build": chain.seconds}
    t0 = time.perf_counter()
    w = chain.weights(frr)
    sysm = _system(chain, w)
    scale = chain.modules if chain.semantics == "thesis" else 1
    nt = len(sysm.transient)
    apps_rate = chain.kind_rates(w)[sysm.transient]
    fwd = chain.rule_forward[chain.rule]
    cw = chain.contribution_weights(w)
    fr = np.zeros((chain.n_states, 2))
    np.add.at(fr, (chain.src, np.where(fwd, 0, 1)), cw)
    fr = fr[sysm.transient]
    if sysm.certain and nt:
        lu = _factor(sysm.a)
        m1 = _refined(lu, sysm.a, np.ones(nt))
        if chain.semantics == "thesis":
            m2 = _refined(lu, sysm.a, 2.0 * m1 - 1.0)
        else:
            m2 = 2.0 * _refined(lu, sysm.a, m1)
        e0 = np.zeros(nt)
        e0[0] = 1.0
        occ = _refined(lu, sysm.a, e0, trans="T")
        mean = float(m1[0]) / scale
        var = max(float(m2[0]) - float(m1[0]) ** 2, 0.0) / scale**2
        std = math.sqrt(var)
        by_kind = occ @ apps_rate
        by_dir = occ @ fr
        applications = {k: float(v) for k, v in zip(KIND_NAMES, by_kind)}
        applications["forward"] = float(by_dir[0])
        applications["reversal"] = float(by_dir[1])
        prob = 1.0
    else:
        mean = std = math.inf
        applications = {k: math.inf for k in KIND_NAMES + ("forward", "reversal")}
        prob = _completion_probability(chain, sysm)
    times["solve"] = time.perf_counter() - t0
    ct: tuple[float, ...] = ()
    cp: tuple[float, ...] = ()
    if curve_points > 0:
        t1 = time.perf_counter()
        h = horizon if horizon is not None else (mean + 5.0 * std if math.isfinite(mean) else None)
        grid, probs = completion_curve(chain, w, h, curve_points, sysm)
        ct = tuple(float(x) for x in grid)
        cp = tuple(float(x) for x in probs)
        times["curve"] = time.perf_counter() - t1
    return Analysis(chain.semantics, chain.modules, None if frr is None else float(frr),
                    chain.n_states, int(sysm.off.nnz), mean, std, prob, applications, ct, cp, times)


def _completion_probability(chain: Chain, sysm: _System) -> float:
    """P(ever complete) from the all-free state, solving on the states that can complete."""
    if chain.goal[0]:
        return 1.0
    if not sysm.reach[0]:
        return 0.0
    ok = np.flatnonzero(sysm.reach & ~chain.goal)
    sub = sysm.off[ok][:, ok]
    a = (sp.diags(sysm.exit[ok]) - sub).tocsc()
    b = np.asarray(sysm.off[ok][:, np.flatnonzero(chain.goal)].sum(axis=1)).ravel()
    x = spla.splu(a).solve(b)
    return float(x[int(np.searchsorted(ok, 0))])


def completion_curve(chain: Chain, w: F64, horizon: float | None, points: int,
                     sysm: _System | None = None) -> tuple[F64, F64]:
    """P(first completion by time t) at ``points`` evenly spaced t in [0, horizon] (frames for
    ``thesis``, time units for ``ctmc``), by uniformisation.

    Raises
    ------
    CurveTooLong : more than ``MAX_CURVE_STEPS`` vector products would be needed.
    """
    if sysm is None:
        sysm = _system(chain, w)
    tr = sysm.transient
    nt = len(tr)
    q = float(sysm.exit[tr].max()) if nt else 1.0
    if q <= 0.0:
        q = 1.0
    # R restricted to transient states (mass leaving to goals is lost: survival = sum).
    sub = sysm.off[tr][:, tr] / q
    r_t = (sub.T + sp.diags(1.0 - sysm.exit[tr] / q)).tocsr()
    thesis = chain.semantics == "thesis"
    scale = chain.modules if thesis else 1

    def tail_end(steps: float) -> int:
        # the last j whose binomial/Poisson weight matters at `steps` (k attempts, or t)
        lam = steps * q
        sd = math.sqrt(max(lam * (1.0 - q) if thesis else lam, 0.0))
        return int(lam + 10.0 * sd + 20)

    if not thesis and horizon is not None and tail_end(horizon) > UNIFORMISATION_BUDGET and nt:
        return _curve_stiff(sysm, horizon, points)
    v = np.zeros(nt)
    if nt:
        v[0] = 1.0
    surv: list[float] = [float(v.sum())]
    # Quasi-stationary detection: once the normalised vector stops changing it is the dominant
    # eigenvector of R and the survival decays geometrically, s_j = s_J rho^(j-J), with an error
    # at most the L1 distance of the normalised vector from it (R is substochastic).
    rho: float | None = None
    prev = v.copy()
    check_every = 256

    def step() -> bool:
        nonlocal v, prev, rho
        v = r_t @ v
        total = float(v.sum())
        surv.append(total)
        if total < 1e-300:
            rho = 0.0
            return True
        if len(surv) % check_every == 0:
            u = v / total
            if float(np.abs(u - prev).sum()) < QSD_TOLERANCE:
                nxt = r_t @ u
                rho = float(nxt.sum())
                return True
            prev = u
        return False

    if horizon is None:
        # until 99.9% complete; the horizon is then where that happens
        while surv[-1] > 1e-3 and rho is None:
            if len(surv) > MAX_CURVE_STEPS:
                raise CurveTooLong(f"more than {MAX_CURVE_STEPS:,} uniformisation steps")
            step()
        if rho is not None and surv[-1] > 1e-3 and 0.0 < rho < 1.0:
            extra = math.log(1e-3 / surv[-1]) / math.log(rho)
            horizon = (len(surv) - 1 + extra) / q / scale
        else:
            horizon = (len(surv) - 1) / q / scale
    steps_max = horizon * scale if thesis else horizon
    need = tail_end(steps_max)
    while len(surv) <= need and rho is None:
        if len(surv) > MAX_CURVE_STEPS:
            raise CurveTooLong(f"{need:,} uniformisation steps needed (limit {MAX_CURVE_STEPS:,}); "
                               f"the chain is stiff: exit weights up to {q:.3g} per "
                               f"{'attempt' if thesis else 'time unit'} over a horizon of {horizon:.4g}")
        step()
    s = np.array(surv)
    if rho is not None and len(s) <= need:
        s = np.concatenate((s, s[-1] * rho ** np.arange(1, need - len(s) + 2)))
    grid = np.linspace(0.0, horizon, points)
    probs = np.empty(points)
    for i, t in enumerate(grid):
        lam = (math.floor(t * scale + 1e-9) if thesis else t) * q
        sd = math.sqrt(lam * (1.0 - q) if thesis else lam)
        lo = max(0, int(lam - 12.0 * sd - 20))
        hi = min(len(s), int(lam + 12.0 * sd + 21))
        j = np.arange(lo, hi)
        if thesis:
            weights = stats.binom.pmf(j, math.floor(t * scale + 1e-9), q)
        else:
            weights = stats.poisson.pmf(j, lam)
        probs[i] = 1.0 - float(weights @ s[lo:hi])
    return grid, np.clip(probs, 0.0, 1.0)


def _curve_stiff(sysm: _System, horizon: float, points: int) -> tuple[F64, F64]:
    """The CTMC curve by integrating dp/dt = p Q_TT with a stiff implicit method (BDF, sparse
    Jacobian): not exact like uniformisation, but accurate to the tolerances (about 1e-7) where
    uniformisation would take more than ``UNIFORMISATION_BUDGET`` steps."""
    from scipy.integrate import solve_ivp  # type: ignore[import-untyped]

    jac = (-sysm.a.T).tocsr()
    nt = jac.shape[0]
    p0 = np.zeros(nt)
    p0[0] = 1.0
    grid = np.linspace(0.0, horizon, points)
    sol = solve_ivp(lambda _t, p: jac @ p, (0.0, horizon), p0, method="BDF", t_eval=grid,
                    jac=jac, rtol=STIFF_RTOL, atol=STIFF_ATOL)
    if not sol.success:  # pragma: no cover - BDF on a linear system does not fail in practice
        raise CurveTooLong(f"stiff integration failed: {sol.message}")
    probs = 1.0 - sol.y.sum(axis=0)
    return grid, np.clip(probs, 0.0, 1.0)
