"""Exact quantities of an absorbing chain: expected time, second moment, occupation, and the
completion-time distribution.

Let T be the transient (non-goal) states and ``A = diag(exit) − M_TT`` where ``M`` is the
off-diagonal matrix of :func:`transition_matrix` and ``exit`` its row sums (goal states included in
the sums). For ``thesis`` A is ``I − P_TT`` (self-loops cancel), for ``ctmc`` it is ``−Q_TT``.
Then, with one factorisation of A (a sparse LU; or, for large reversible chains, a multigrid
hierarchy, :class:`_Multigrid`):

* expected steps / time ``m = A⁻¹ 1`` (thesis: attempts, divided by N for frames);
* second moment: thesis ``A⁻¹ (2m − 1)`` (a step is one attempt), ctmc ``2 A⁻¹ m``;
* expected occupation from the all-free state ``n = A⁻ᵀ e₀`` (attempts spent, or time spent,
  in each state), so the expected applications of a rule kind are ``n · a_k = e₀ · A⁻¹ a_k``
  with ``a_k`` the per-state weight of that kind's applications (the completing one included);
  the iterative solvers use the second form.

The completion curve P(T ≤ t) is uniformisation: for ``thesis`` the attempt chain is written
``P = (1 − q) I + q R`` with ``q`` the largest exit probability, so ``P^k = Σ_j Binom(k, j; q) R^j``
and one pass of vector products ``e₀ R^j`` serves every k; for ``ctmc`` the Poisson weights of
rate ``Λ t`` replace the binomial ones. Both are exact up to the truncated tail (< 1e-12).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp  # type: ignore[import-untyped]
import scipy.sparse.linalg as spla  # type: ignore[import-untyped]
from scipy import stats
from scipy.sparse import csgraph

from ggc.model.chain import KIND_NAMES, Chain
from ggc.model.graph import can_reach
from ggc.progress import Progress, ProgressFactory

__all__ = ["Analysis", "WeightsOverflow", "analyse", "balance", "completion_curve", "expected_time", "transition_matrix",
           "CurveTooLong", "SOLVERS"]

F64 = npt.NDArray[np.float64]

#: Uniformisation steps the completion curve may take before giving up on exactness: at most
#: this many, and at most MAX_CURVE_WORK / (transitions) (each step is one sparse product).
MAX_CURVE_STEPS = 2_000_000
#: Uniformisation steps between two progress reports of a completion curve.
CURVE_TICK = 1024
MAX_CURVE_WORK = 15_000_000_000
#: Needing this many times the allowed steps, the curve is refused at once instead of trying
#: whether the quasi-stationary shortcut comes early enough.
HOPELESS = 1000
#: L1 change of the normalised transient vector below which it counts as quasi-stationary.
QSD_TOLERANCE = 1e-10
#: A quasi-stationary decay rate this close to 1 is no decay: the mass left is stuck (a rule
#: set that can reach a state with no way out), and the curve has settled.
RHO_STUCK = 1e-9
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
    #: The linear solver that was used: ``lu``, ``multigrid`` or ``bicgstab``.
    solver: str = "lu"
    #: Why the completion curve that was asked for is missing (it would take too long), or None.
    curve_skipped: str | None = None


@dataclass(slots=True)
class _System:
    transient: npt.NDArray[np.int64]
    pos: npt.NDArray[np.int64]
    a: sp.csc_matrix
    off: sp.csr_matrix
    exit: F64
    certain: bool
    reach: npt.NDArray[np.bool_]


def transition_matrix(chain: Chain, w: F64) -> sp.csr_matrix:
    """The off-diagonal transition matrix of ``chain`` under rule weights ``w`` (probabilities
    per attempt, or rates), self-loops dropped, duplicates summed. Goal rows are empty
    (absorbing)."""
    n = chain.n_states
    cw = chain.contribution_weights(w)
    keep = chain.src != chain.dst
    m = sp.csr_matrix((cw[keep], (chain.src[keep], chain.dst[keep])), shape=(n, n))
    m.sum_duplicates()
    return m


class WeightsOverflow(FloatingPointError):
    """The rates of a chain are beyond double precision (a weight or FRR near 1e308)."""

    def __init__(self, largest: float) -> None:
        super().__init__(f"the rates overflow double precision (the largest rule weight is {largest:.3g})")
        self.largest = largest


def _system(chain: Chain, w: F64) -> _System:
    with np.errstate(over="ignore", invalid="ignore"):
        off = transition_matrix(chain, w)
        exit_ = np.asarray(off.sum(axis=1)).ravel()
    if not (np.isfinite(off.data).all() and np.isfinite(exit_).all()):
        raise WeightsOverflow(float(np.max(w)))
    goal = chain.goal
    transient = np.flatnonzero(~goal)
    pos = np.full(chain.n_states, -1, dtype=np.int64)
    pos[transient] = np.arange(len(transient))
    # States that can complete: backward reachability from the goals on the graph.
    reach = can_reach(off, np.flatnonzero(goal).tolist())
    certain = bool(reach.all())
    sub = off[transient][:, transient]
    a = (sp.diags(exit_[transient]) - sub).tocsc()
    return _System(transient, pos, a, off, exit_, certain, reach)


#: Up to this many transient states ``auto`` always uses the sparse LU (exact, and quick).
SMALL_LIMIT = 2_000
#: Above it, reversible chains use multigrid (at 26,000 states 0.3 s against the LU's 36 s: the
#: fill-in explodes on these chains, and a 1.4e5-state chain does not factor in 300 s); other
#: chains use the LU up to this many states and Jacobi BiCGSTAB above.
DIRECT_LIMIT = 30_000
#: Relative residual at which the iterative solvers stop. Near 1e-14 the residual of a solution
#: of magnitude E[T] is rounding noise, so tighter would not converge.
ITERATIVE_RTOL = 1e-12
#: Detailed balance must hold to this absolute error in log(π_i P_ij / π_j P_ji).
BALANCE_TOLERANCE = 1e-8


class _Iterative:
    """BiCGSTAB with a Jacobi preconditioner, behind the ``solve(b)`` of a SuperLU: the fallback
    for large chains that are not reversible. (Transposed solves are the LU's only: on the
    iterative paths :func:`analyse` uses forward solves.)"""

    def __init__(self, a: sp.csc_matrix) -> None:
        self.a = a.tocsr()
        self.d = a.diagonal()

    def solve(self, b: F64, trans: str = "N") -> F64:
        if trans != "N":
            raise ValueError("the iterative solvers solve A x = b only")
        m = spla.LinearOperator(self.a.shape, lambda v: v / self.d)
        return _bicgstab(self.a, b, m, 100_000)


def _bicgstab(op: sp.csr_matrix, b: F64, m: spla.LinearOperator, maxiter: int) -> F64:
    x, info = spla.bicgstab(op, b, M=m, rtol=ITERATIVE_RTOL, atol=0.0, maxiter=maxiter)
    if info != 0:
        raise ArithmeticError(f"BiCGSTAB did not converge ({info})")
    out: F64 = np.asarray(x, dtype=np.float64)
    return out


def _off_diagonal(a: sp.spmatrix) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """``M`` and ``Mᵀ`` of ``A = diag(exit) − M``, CSR with sorted indices."""
    off = (sp.diags(a.diagonal()) - a.tocsr()).tocsr()
    off.eliminate_zeros()
    off.sort_indices()
    offt = off.T.tocsr()
    offt.sort_indices()
    return off, offt


def _balance(off: sp.csr_matrix, offt: sp.csr_matrix) -> F64 | None:
    n = off.shape[0]
    if n == 0:
        return np.zeros(0)
    if off.nnz and float(off.data.min()) <= 0.0:
        return None
    if not (np.array_equal(off.indptr, offt.indptr) and np.array_equal(off.indices, offt.indices)):
        return None  # some transition has no reverse
    ratio = np.log(off.data) - np.log(offt.data)  # log π_j − log π_i on the entry (i, j)
    order, pred = csgraph.breadth_first_order(off, 0, directed=True, return_predecessors=True)
    if len(order) != n:
        return None  # not irreducible from the start: the balance would not be unique
    lp = np.zeros(n)
    kids = order[1:]
    parents = pred[kids]
    step = np.asarray(sp.csr_matrix((ratio, off.indices, off.indptr), shape=(n, n))[parents, kids]).ravel()
    for j, p, e in zip(kids.tolist(), parents.tolist(), step.tolist()):
        lp[j] = lp[p] + e
    rows = np.repeat(np.arange(n), np.diff(off.indptr))
    if float(np.abs(lp[off.indices] - lp[rows] - ratio).max(initial=0.0)) > BALANCE_TOLERANCE:
        return None
    return lp


def balance(a: sp.spmatrix) -> F64 | None:
    """``log π`` (up to a constant) if the chain of ``A = diag(exit) − M`` satisfies detailed
    balance, ``π_i M_ij = π_j M_ji`` for every transition, else None.

    RSGP chains do: every rule but the final one has its reversal, and for both the thesis
    scheduler and mass action the two directions of a transition balance. π then follows from
    the ratios ``M_ij / M_ji`` along a breadth-first spanning tree, and every other transition
    is checked against it (Kolmogorov's criterion)."""
    return _balance(*_off_diagonal(a))


class _Multigrid:
    """Reversible chains: BiCGSTAB on ``A`` preconditioned by algebraic multigrid on its
    symmetrisation.

    With ``D = diag(π)``, detailed balance makes ``S = D^½ A D^-½`` symmetric positive definite
    (its off-diagonal entries are ``−√(M_ij M_ji)``, no π needed), and smoothed-aggregation AMG
    (pyamg) builds a good V-cycle for it. Solving with ``S`` itself (CG) is not accurate here:
    π spans tens of orders of magnitude, and the start state, where the answer is read, has a
    tiny π. So the Krylov method runs on ``A`` in its own scaling, with the V-cycle carried
    over, ``M⁻¹ = D^-½ V D^½``; its residual is the true one."""

    def __init__(self, a: sp.csc_matrix, log_pi: F64, off: sp.csr_matrix, offt: sp.csr_matrix) -> None:
        import pyamg  # type: ignore[import-untyped]

        self.a = a.tocsr()
        n = a.shape[0]
        sym = sp.csr_matrix((-np.sqrt(off.data * offt.data), off.indices, off.indptr), shape=(n, n))
        s_mat = (sym + sp.diags(self.a.diagonal())).tocsr()
        self.root = np.exp(0.5 * (log_pi - float(log_pi.max())))
        np.maximum(self.root, 1e-150, out=self.root)
        # pyamg estimates spectral radii from np.random's global generator: seed it for the
        # set-up (and put it back), so the same chain gives byte-identical figures every run.
        saved = np.random.get_state()
        np.random.seed(0)
        try:
            hierarchy = pyamg.smoothed_aggregation_solver(s_mat, symmetry="symmetric", max_coarse=500)
        finally:
            np.random.set_state(saved)
        for level in hierarchy.levels:
            # pyamg keeps BSR matrices, whose Gauss-Seidel kernel is 2-3x slower than CSR's
            level.A = level.A.tocsr()
        self.vcycle = hierarchy.aspreconditioner(cycle="V")

    def solve(self, b: F64, trans: str = "N") -> F64:
        if trans != "N":
            raise ValueError("the iterative solvers solve A x = b only")
        root, v = self.root, self.vcycle
        m = spla.LinearOperator(self.a.shape, lambda r: v.matvec(r * root) / root)
        return _bicgstab(self.a, b, m, 2_000)


#: The linear solvers: ``direct`` (sparse LU), ``iterative`` (multigrid for reversible chains,
#: else Jacobi BiCGSTAB), ``auto`` (see SMALL_LIMIT and DIRECT_LIMIT).
SOLVERS: tuple[str, ...] = ("auto", "direct", "iterative")


def _factor(a: sp.csc_matrix, solver: str = "auto") -> spla.SuperLU | _Iterative | _Multigrid:
    if solver not in SOLVERS:
        raise ValueError(f"solver is one of {', '.join(SOLVERS)}, not {solver!r}")
    n = a.shape[0]
    if solver == "direct" or (solver == "auto" and n <= SMALL_LIMIT):
        return spla.splu(a)
    off, offt = _off_diagonal(a)
    log_pi = _balance(off, offt)
    if log_pi is not None:
        return _Multigrid(a, log_pi, off, offt)
    return spla.splu(a) if solver == "auto" and n <= DIRECT_LIMIT else _Iterative(a)


def solver_used(lu: spla.SuperLU | _Iterative | _Multigrid) -> str:
    """The name reported for a factorisation: ``lu``, ``multigrid`` or ``bicgstab``."""
    return "multigrid" if isinstance(lu, _Multigrid) else "bicgstab" if isinstance(lu, _Iterative) else "lu"


def _refined(lu: spla.SuperLU | _Iterative | _Multigrid, a: sp.csc_matrix, b: F64, trans: str = "N", rounds: int = 3) -> F64:
    """``A x = b`` by the LU, with a few rounds of iterative refinement: at large or tiny FRR
    the chain is stiff (exit weights over many orders of magnitude) and one solve loses digits."""
    x = lu.solve(b, trans=trans)
    op = a.T if trans == "T" else a
    if isinstance(lu, (_Iterative, _Multigrid)):
        rounds = 0  # already solved to a relative residual of ITERATIVE_RTOL
    for _ in range(rounds):
        r = b - op @ x
        if not np.abs(r).max() > 1e-15 * max(float(np.abs(b).max()), 1e-300):
            break
        x = x + lu.solve(r, trans=trans)
    out: F64 = np.asarray(x, dtype=np.float64)
    return out


def expected_time(chain: Chain, w: F64, solver: str = "auto") -> float:
    """The expected time to completion (frames or time units) under rule weights ``w``; inf if
    some reachable state cannot complete. The function the FRR optimiser minimises."""
    sysm = _system(chain, w)
    if not sysm.certain:
        return math.inf
    m = _refined(_factor(sysm.a, solver), sysm.a, np.ones(len(sysm.transient)))
    scale = chain.modules if chain.semantics == "thesis" else 1
    return float(m[0]) / scale


def analyse(chain: Chain, frr: float | None = None, curve_points: int = 0,
            horizon: float | None = None, solver: str = "auto",
            progress: ProgressFactory | None = None) -> Analysis:
    """Expected time, standard deviation, applications by kind and (with ``curve_points`` > 0)
    the completion curve of ``chain`` with FRR ``frr`` (None: the rule set's own weights).

    The curve spans ``[0, horizon]`` (default: mean + 5 standard deviations, or until the
    probability of not having completed is below 1e-3 when the mean is infinite). ``progress``
    is asked for the stage ``completion curve``, whose units are uniformisation steps.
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
        lu = _factor(sysm.a, solver)
        method = solver_used(lu)
        m1 = _refined(lu, sysm.a, np.ones(nt))
        if chain.semantics == "thesis":
            m2 = _refined(lu, sysm.a, 2.0 * m1 - 1.0)
        else:
            m2 = 2.0 * _refined(lu, sysm.a, m1)
        if isinstance(lu, spla.SuperLU):
            e0 = np.zeros(nt)
            e0[0] = 1.0
            occ = _refined(lu, sysm.a, e0, trans="T")
            by_kind = occ @ apps_rate
            by_dir = occ @ fr
        else:
            # occᵀ a = e₀ᵀ A⁻¹ a: one solve per quantity. The iterative solvers are accurate on
            # these right-hand sides, whose solutions are all of the size of E[T]; the occupation
            # itself (Aᵀ x = e₀) spans as many orders of magnitude as π and is not.
            per = [float(_refined(lu, sysm.a, np.ascontiguousarray(c))[0])
                   for c in (apps_rate[:, 0], apps_rate[:, 1], apps_rate[:, 2], fr[:, 0])]
            by_kind = np.array(per[:3])
            by_dir = np.array([per[3], sum(per[:3]) - per[3]])
        mean = float(m1[0]) / scale
        var = max(float(m2[0]) - float(m1[0]) ** 2, 0.0) / scale**2
        std = math.sqrt(var)
        applications = {k: float(v) for k, v in zip(KIND_NAMES, by_kind)}
        applications["forward"] = float(by_dir[0])
        applications["reversal"] = float(by_dir[1])
        prob = 1.0
    else:
        mean = std = math.inf
        applications = {k: math.inf for k in KIND_NAMES + ("forward", "reversal")}
        prob = _completion_probability(chain, sysm)
        method = "lu"
    times["solve"] = time.perf_counter() - t0
    ct: tuple[float, ...] = ()
    cp: tuple[float, ...] = ()
    skipped: str | None = None
    if curve_points > 0:
        t1 = time.perf_counter()
        h = horizon if horizon is not None else (mean + 5.0 * std if math.isfinite(mean) else None)
        try:
            grid, probs = completion_curve(chain, w, h, curve_points, sysm, never=1.0 - prob,
                                           progress=None if progress is None else progress("completion curve"))
        except CurveTooLong as exc:
            skipped = str(exc)
        else:
            ct = tuple(float(x) for x in grid)
            cp = tuple(float(x) for x in probs)
        times["curve"] = time.perf_counter() - t1
    return Analysis(chain.semantics, chain.modules, None if frr is None else float(frr),
                    chain.n_states, int(sysm.off.nnz), mean, std, prob, applications, ct, cp, times,
                    method, skipped)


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
                     sysm: _System | None = None, never: float = 0.0,
                     progress: Progress | None = None) -> tuple[F64, F64]:
    """P(first completion by time t) at ``points`` evenly spaced t in [0, horizon] (frames for
    ``thesis``, time units for ``ctmc``), by uniformisation. ``never`` is the probability of
    never completing (a rule set that can get stuck): without a ``horizon`` the curve runs until
    it is within 0.1% of its limit, ``1 - never``. ``progress(steps, needed)`` is told every
    :data:`CURVE_TICK` vector products once the number needed is known.

    Raises
    ------
    CurveTooLong : more vector products would be needed than MAX_CURVE_STEPS and
        MAX_CURVE_WORK allow.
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
        if nt > DIRECT_LIMIT:
            raise CurveTooLong(f"the stiff integrator factors the chain, and {nt:,} states are more "
                               f"than {DIRECT_LIMIT:,}")
        return _curve_stiff(sysm, horizon, points)
    budget = min(MAX_CURVE_STEPS, max(10_000, MAX_CURVE_WORK // max(int(r_t.nnz), 1)))
    if horizon is not None and tail_end(horizon * scale if thesis else horizon) > HOPELESS * budget:
        raise CurveTooLong(f"{tail_end(horizon * scale if thesis else horizon):,} uniformisation steps "
                           f"needed (limit {budget:,}, {r_t.nnz:,} non-zeros each)")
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
        # until within 0.1% of the limit (99.9% complete when completion is certain); the
        # horizon is then where that happens
        tol = 1e-3 * (1.0 - never)
        while surv[-1] - never > tol and rho is None:
            if len(surv) > budget:
                raise CurveTooLong(f"more than {budget:,} uniformisation steps")
            step()
        left = surv[-1] - never
        if rho is not None and left > tol and 0.0 < rho < 1.0 - RHO_STUCK:
            # The survival decays geometrically to its limit from here (the quasi-stationary
            # part is what has not yet completed nor got stuck).
            extra = math.log(tol / left) / math.log(rho)
            if extra > HOPELESS * budget:
                raise CurveTooLong(f"the curve settles only after about {extra:,.0f} uniformisation "
                                   f"steps (decay {rho:.12g} per step; limit {HOPELESS * budget:,})")
            horizon = (len(surv) - 1 + extra) / q / scale
        else:
            # settled: what has not completed is stuck (rho = 1) or is gone
            horizon = (len(surv) - 1) / q / scale
    steps_max = horizon * scale if thesis else horizon
    need = tail_end(steps_max)
    if progress is not None:
        progress(len(surv) - 1, need + 1)
    while len(surv) <= need and rho is None:
        if len(surv) > budget:
            raise CurveTooLong(f"{need:,} uniformisation steps needed (limit {budget:,}); "
                               f"the chain is stiff: exit weights up to {q:.3g} per "
                               f"{'attempt' if thesis else 'time unit'} over a horizon of {horizon:.4g}")
        step()
        if progress is not None and len(surv) % CURVE_TICK == 0:  # by batches: a call per step costs
            progress(len(surv), need + 1)
    if progress is not None:
        progress(need + 1, need + 1)
    s = np.array(surv)
    if rho is not None and len(s) <= need:
        if need - len(s) > HOPELESS * budget:
            raise CurveTooLong(f"{need:,} uniformisation steps needed (limit {HOPELESS * budget:,})")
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
