"""The well-mixed engines: ``thesis``, the scheduler of the thesis's Chapter 3
(docs/semantics.md §4.1; a frame is N attempts), and ``ssa``, the mass-action CTMC simulated
network-free with Gillespie's direct method (§4.2; time in the rate constants' units). Both run
on the kernels of :mod:`ggc.sim.kernel` and apply ASA (:mod:`ggc.sim.asa`) when ``params.asa``
is set.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import RUN_TOO_LARGE
from ggc.rules.ir import RuleKind, RuleSet
from ggc.sim.asa import ASAParams, broadcast
from ggc.sim.kernel import RC_BUFFER, RC_CHECK, Kernel, KernelState, load, pykernel
from ggc.sim.metrics import Series, TrialResult
from ggc.sim.model import SimModel, build_model, is_target_shape
from ggc.sim.params import DEFAULT_MAX_TIME, SimParams, check_memory

__all__ = ["ThesisEngine", "SSAEngine"]


@functools.lru_cache(maxsize=16)
def _model(rs: RuleSet) -> SimModel:
    return build_model(rs)


#: The most attempts (thesis) a run can count: the kernels keep them in 64-bit integers.
MAX_ATTEMPTS = 2**62


def _check_inputs(rs: RuleSet, n: int) -> None:
    if n < 2:
        raise ValueError(f"a simulation needs at least 2 modules, not {n}")
    if not rs.rules:
        raise ValueError("the rule set has no rules")
    # A module's adjacency row holds every other module: the arrays grow with n².
    check_memory(KernelState.bytes_needed(n), f"a trial of {n:,} modules")


#: The most ASA broadcasts a run may make (--max-time / --msi).
MAX_BROADCASTS = 10**8


def _check_broadcasts(asa: ASAParams | None, max_time: float, unit: str) -> None:
    if asa is not None and max_time / asa.msi > MAX_BROADCASTS:
        raise GgcError(Diagnostic(
            f"--msi {asa.msi:g} over --max-time {max_time:g} {unit} is {max_time / asa.msi:.3g} "
            f"broadcasts; a run makes at most {MAX_BROADCASTS:.0e}", RUN_TOO_LARGE,
            hint=f"give an --msi of at least {max_time / MAX_BROADCASTS:.3g}, or a shorter --max-time"))


def _complete(st: KernelState, model: SimModel) -> bool:
    for cid in np.nonzero(st.csize == model.target_size)[0]:
        members, edges = st.component_members(int(cid))
        if is_target_shape(model, members, edges):
            return True
    return False


def _kinds(model: SimModel, st: KernelState) -> dict[str, int]:
    out = {k.value: 0 for k in RuleKind}
    out["forward"] = 0
    out["reversal"] = 0
    for i, kind in enumerate(model.kinds):
        c = int(st.applied[i])
        out[kind.value] += c
        out["reversal" if model.r_reversal[i] else "forward"] += c
    return out


def _series(st: KernelState, final_time: float) -> Series:
    k = st.nsamples
    n1 = st.n + 1
    times = [float(x) for x in st.s_time[:k]]
    largest = [int(x) for x in st.s_max[:k]]
    seeds = [int(x) for x in st.s_seeds[:k]]
    hist = st.s_hist[: k * n1].reshape(k, n1) if k else np.zeros((0, n1), dtype=np.int32)
    hists = [tuple((s, int(row[s])) for s in range(1, n1) if row[s]) for row in hist]
    # The state at the end (completion or time limit), so that plots reach it.
    if not times or times[-1] < final_time:
        times.append(final_time)
        largest.append(int(st.maxsize))
        seeds.append(int(st.nseeds))
        hists.append(tuple((s, int(st.nsize[s])) for s in range(1, n1) if st.nsize[s]))
    return Series(tuple(times), tuple(largest), tuple(seeds), tuple(hists))


def _drive(st: KernelState, model: SimModel, asa: ASAParams | None, horizon: float,
           advance: Callable[[float], int], finished: Callable[[], bool],
           broadcast_at: Callable[[int], float]) -> tuple[bool, int, int]:
    """Run a kernel (``advance(stop)``) to ``horizon``, pausing at the k-th ASA broadcast
    (``broadcast_at(k)``, k = 1, 2, …) and whenever the kernel asks for a completion check or
    a larger sample buffer. Returns (completed, messages sent, messages received)."""
    k = 1
    next_b = broadcast_at(1) if asa is not None else None
    sent = received = 0
    while True:
        rc = advance(horizon if next_b is None else min(horizon, next_b))
        if rc == RC_BUFFER:
            st.thin_samples()
            continue
        if rc == RC_CHECK:
            if _complete(st, model):
                return True, sent, received
            continue
        if finished():
            return False, sent, received
        assert asa is not None
        s_, r_ = broadcast(st, asa)
        sent += s_
        received += r_
        k += 1
        next_b = broadcast_at(k)


class ThesisEngine:
    """The thesis's well-mixed scheduler (docs/semantics.md §4.1); time in frames."""

    name = "thesis"
    time_unit = "frames"
    #: It runs on the C kernel of :mod:`ggc.sim.kernel` (loaded before --jobs workers start).
    uses_kernel = True

    def run(self, ruleset: RuleSet, n_modules: int, params: SimParams, seed: int) -> TrialResult:
        _check_inputs(ruleset, n_modules)
        model = _model(ruleset)
        n = n_modules
        st = KernelState(model, n, seed, params.sample_cap)
        st.sample_every = n
        kernel: Kernel | None = None if params.python_kernel else load()
        max_time = params.max_time if params.max_time is not None else DEFAULT_MAX_TIME[self.name]
        max_att = int(round(max_time * n))
        _check_broadcasts(params.asa, max_time, "frames")
        if max_att > MAX_ATTEMPTS:
            raise GgcError(Diagnostic(
                f"--max-time {max_time:g} frames at {n:,} modules is {max_att:.3g} attempts; a run "
                f"counts at most 2^62 ({MAX_ATTEMPTS:.3g})", RUN_TOO_LARGE,
                hint=f"give a --max-time of at most {MAX_ATTEMPTS // n:,} frames"))

        def advance(stop: float) -> int:
            stop_att = int(stop)
            return kernel.thesis_run(st, stop_att) if kernel is not None else pykernel.thesis_run(st, stop_att)

        # The broadcasts fall on whole attempts: frame k·MSI is attempt round(k·MSI·N).
        completed, sent, received = _drive(
            st, model, params.asa, max_att, advance, lambda: st.t >= max_att,
            lambda k: float(round(k * params.asa.msi * n)) if params.asa is not None else 0.0)
        end = st.t / n
        return TrialResult(
            seed=seed, completed=completed, time=end if completed else None, end_time=end,
            steps=int(st.t), applications=_kinds(model, st), messages_sent=sent,
            messages_received=received, series=_series(st, end))


class SSAEngine:
    """Network-free Gillespie simulation of the rule set's CTMC; time in time units."""

    name = "ssa"
    time_unit = "time units"
    uses_kernel = True
    #: Initial sampling interval (it doubles whenever the sample buffer fills).
    sample_dt = 2.0 ** -10
    max_events = 2**62

    def run(self, ruleset: RuleSet, n_modules: int, params: SimParams, seed: int) -> TrialResult:
        _check_inputs(ruleset, n_modules)
        model = _model(ruleset)
        st = KernelState(model, n_modules, seed, params.sample_cap)
        st.sample_dt = self.sample_dt
        kernel: Kernel | None = None if params.python_kernel else load()
        max_time = params.max_time if params.max_time is not None else DEFAULT_MAX_TIME[self.name]
        max_events = self.max_events
        _check_broadcasts(params.asa, max_time, "time units")

        def advance(stop: float) -> int:
            if kernel is not None:
                return kernel.ssa_run(st, stop, max_events)
            return pykernel.ssa_run(st, stop, max_events)

        completed, sent, received = _drive(
            st, model, params.asa, max_time, advance,
            lambda: st.time >= max_time or st.t >= max_events,
            lambda k: k * params.asa.msi if params.asa is not None else 0.0)
        end = float(st.time)
        return TrialResult(
            seed=seed, completed=completed, time=end if completed else None, end_time=end,
            steps=int(st.fired), applications=_kinds(model, st), messages_sent=sent,
            messages_received=received, series=_series(st, end))
