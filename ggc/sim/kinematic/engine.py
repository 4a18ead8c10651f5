"""The ``kinematic`` engine: :class:`KinematicEngine` behind ggc.sim's Engine interface.

A trial is a pure function of (rule set, N, SimParams, seed, KinematicParams): one numpy
generator seeded with ``seed`` drives everything. Time is in seconds of simulated time;
``TrialResult.steps`` counts time steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ggc.progress import Progress
from ggc.rules.ir import RuleKind, RuleSet
from ggc.sim.kinematic.controller import MODE_NAMES, Config, Controller
from ggc.sim.kinematic.params import DEFAULT_MAX_SECONDS, KinematicParams
from ggc.sim.kinematic.swarm import SwarmWorld
from ggc.sim.kinematic.world import World
from ggc.sim.metrics import Series, TrialResult
from ggc.sim.params import SimParams, check_memory

__all__ = ["KinematicEngine", "KinematicTrialResult", "run_world", "run_swarm"]


@dataclass(frozen=True, slots=True)
class KinematicTrialResult(TrialResult):
    """A trial's result plus what only a spatial simulation measures."""

    distance: float = 0.0
    failed_dockings: int = 0
    dockings: int = 0
    arena: float = 0.0
    embedding: str = ""

    def to_json(self, with_series: bool = True) -> dict[str, Any]:
        d = TrialResult.to_json(self, with_series)
        d["kinematic"] = {"distance": round(self.distance, 6), "failed_dockings": self.failed_dockings,
                          "dockings": self.dockings, "arena": self.arena, "embedding": self.embedding}
        return d


class _Sampled(Protocol):
    """What the sampler reads of a world."""

    @property
    def steps(self) -> int: ...

    @property
    def time(self) -> float: ...

    def largest(self) -> int: ...

    def live_seeds(self) -> int: ...

    def histogram(self) -> dict[int, int]: ...


class _Sampler:
    """Evenly spaced samples, at most ``cap`` (the spacing doubles when the buffer fills)."""

    def __init__(self, cap: int) -> None:
        self.cap = cap
        self.every = 1
        self.time: list[float] = []
        self.largest: list[int] = []
        self.seeds: list[int] = []
        self.hist: list[tuple[tuple[int, int], ...]] = []

    def take(self, w: _Sampled) -> None:
        if w.steps % self.every:
            return
        if len(self.time) >= self.cap:
            for lst in (self.time, self.largest, self.seeds, self.hist):
                del lst[1::2]
            self.every *= 2
            if w.steps % self.every:
                return
        self.time.append(round(w.time, 9))
        self.largest.append(w.largest())
        self.seeds.append(w.live_seeds())
        self.hist.append(tuple(sorted(w.histogram().items())))

    def series(self, w: _Sampled) -> Series:
        if not self.time or self.time[-1] < round(w.time, 9):
            self.time.append(round(w.time, 9))
            self.largest.append(w.largest())
            self.seeds.append(w.live_seeds())
            self.hist.append(tuple(sorted(w.histogram().items())))
        return Series(tuple(self.time), tuple(self.largest), tuple(self.seeds), tuple(self.hist))


def _kinds(rs: RuleSet, applied: Callable[[int], int]) -> dict[str, int]:
    """Applications by rule kind and by direction; ``applied(i)``: of the i-th rule (0-based)."""
    out = {k.value: 0 for k in RuleKind}
    out["forward"] = 0
    out["reversal"] = 0
    for i, r in enumerate(rs.rules):
        c = applied(i)
        out[r.kind.value] += c
        out["reversal" if r.reverse_of is not None else "forward"] += c
    return out


#: About how many bytes the world takes per module (measured: 880 at 20,000 modules; the rest
#: of a run's memory does not grow with N).
BYTES_PER_MODULE = 1024


#: Steps between two reports of a trial's progress (10 s of world time at dt 0.1 s).
PROGRESS_STEPS = 100


def run_world(ruleset: RuleSet, n_modules: int, params: SimParams, seed: int,
              kparams: KinematicParams | None = None,
              on_step: Callable[[World], None] | None = None,
              progress: Progress | None = None) -> tuple[KinematicTrialResult, World]:
    """One trial; ``on_step`` (tests, animation) sees the world after set-up and every step;
    ``progress(seconds, max_seconds)`` follows the world's time every :data:`PROGRESS_STEPS`
    steps (and reaches ``max_seconds`` when the trial ends, complete or not)."""
    if n_modules < 2:
        raise ValueError(f"a simulation needs at least 2 modules, not {n_modules}")
    if not ruleset.rules:
        raise ValueError("the rule set has no rules")
    check_memory(n_modules * BYTES_PER_MODULE, f"a kinematic world of {n_modules:,} modules")
    kp = kparams if kparams is not None else KinematicParams()
    w = World(ruleset, n_modules, kp, seed, params.asa)
    max_time = params.max_time if params.max_time is not None else DEFAULT_MAX_SECONDS
    max_steps = int(math.ceil(max_time / kp.dt - 1e-9))
    sampler = _Sampler(params.sample_cap)
    sampler.take(w)
    if on_step is not None:
        on_step(w)
    horizon = int(math.ceil(max_time))
    while w.steps < max_steps and not w.completed:
        w.step()
        sampler.take(w)
        if on_step is not None:
            on_step(w)
        if progress is not None and w.steps % PROGRESS_STEPS == 0:
            progress(min(int(w.time), horizon - 1), horizon)
    if progress is not None:
        progress(horizon, horizon)
    end = round(w.time, 9)
    res = KinematicTrialResult(
        seed=seed, completed=w.completed, time=end if w.completed else None, end_time=end,
        steps=w.steps, applications=_kinds(w.rs, lambda i: int(w.applied[i])), messages_sent=w.messages_sent,
        messages_received=w.messages_received, series=sampler.series(w),
        distance=float(w.distance.sum()), failed_dockings=w.failed_dockings, dockings=w.dockings,
        arena=w.side, embedding=w.emb.source)
    return res, w


class _SwarmView:
    """A firmware world as the sampler reads it: its structures found once per step."""

    def __init__(self, w: SwarmWorld) -> None:
        self.w = w
        self._at = -1
        self._sizes: list[int] = []

    @property
    def steps(self) -> int:
        return self.w.steps

    @property
    def time(self) -> float:
        return self.w.time

    def _structure_sizes(self) -> list[int]:
        if self._at != self.w.steps:
            self._sizes = [len(s) for s in self.w.structures()]
            self._at = self.w.steps
        return self._sizes

    def largest(self) -> int:
        sizes = self._structure_sizes()
        return sizes[0] if sizes else 1

    def live_seeds(self) -> int:
        return len(self._structure_sizes())

    def histogram(self) -> dict[int, int]:
        sizes = self._structure_sizes()
        out: dict[int, int] = {}
        free = int(self.w.alive.sum()) - sum(sizes)
        if free:
            out[1] = free
        for k in sizes:
            out[k] = out.get(k, 0) + 1
        return out


def run_swarm(ruleset: RuleSet, n_modules: int, params: SimParams, seed: int, controller: Controller,
              kparams: KinematicParams | None = None, loss: float = 0.0, latency: float = 0.0,
              on_step: Callable[[SwarmWorld], None] | None = None) -> tuple[KinematicTrialResult, SwarmWorld]:
    """One trial in which the compiled module controller takes every decision
    (:class:`~ggc.sim.kinematic.swarm.SwarmWorld`, invariants checked every step), with the
    result in the format of :func:`run_world`'s. ASA's MSI, MPP and Psplit come from
    ``params.asa``; ``loss`` and ``latency`` are the radio's. ``failed_dockings`` counts
    approaches given up, ``dockings`` construction rules applied. ``controller``: the
    controller built from ``ruleset``'s firmware files (:func:`load_controller`; the simulator
    does not write firmware itself, the emitters are a layer above it)."""
    if n_modules < 2:
        raise ValueError(f"a simulation needs at least 2 modules, not {n_modules}")
    if not ruleset.rules:
        raise ValueError("the rule set has no rules")
    check_memory(n_modules * BYTES_PER_MODULE, f"a kinematic world of {n_modules:,} modules")
    kp = kparams if kparams is not None else KinematicParams()
    ctl = controller
    asa = params.asa
    cfg = Config(msi=asa.msi, mpp=asa.mpp, psplit=asa.psplit) if asa is not None else Config()
    w = SwarmWorld(ctl, n_modules, kp, seed, cfg, loss=loss, latency=latency)
    view = _SwarmView(w)
    max_time = params.max_time if params.max_time is not None else DEFAULT_MAX_SECONDS
    max_steps = int(math.ceil(max_time / kp.dt - 1e-9))
    sampler = _Sampler(params.sample_cap)
    sampler.take(view)
    if on_step is not None:
        on_step(w)
    approach = MODE_NAMES.index("approach")
    failed = 0
    while w.steps < max_steps and not w.completed:
        was = w.mode == approach
        w.step()
        failed += int((was & (w.mode != approach) & ~(w.link >= 0).any(axis=1)).sum())
        sampler.take(view)
        if on_step is not None:
            on_step(w)
    end = round(w.time, 9)
    connects = {e["rule"] for e in ctl.tables["entries"] if e["action"] == "connect"}
    res = KinematicTrialResult(
        seed=seed, completed=w.completed, time=end if w.completed else None, end_time=end,
        steps=w.steps, applications=_kinds(ruleset, lambda i: int(w.applied.get(ruleset.rules[i].id, 0))),
        messages_sent=w.sent, messages_received=w.delivered, series=sampler.series(view),
        distance=float(np.asarray(w.distance).sum()), failed_dockings=failed,
        dockings=sum(c for r, c in w.applied.items() if r in connects), arena=w.side, embedding="layout")
    return res, w


class KinematicEngine:
    """2D kinematic simulation (no physics engine); time in seconds."""

    time_unit = "seconds"

    def __init__(self, kparams: KinematicParams | None = None, name: str = "kinematic") -> None:
        self.kparams = kparams if kparams is not None else KinematicParams()
        self.name = name

    #: ``run`` takes a ``progress`` callback for the world's time (:func:`run_world`).
    reports_world_time = True

    def run(self, ruleset: RuleSet, n_modules: int, params: SimParams, seed: int,
            progress: Progress | None = None) -> TrialResult:
        return run_world(ruleset, n_modules, params, seed, self.kparams, progress=progress)[0]
