"""The kinematic engines: :class:`KinematicEngine` behind ggc.sim's Engine interface.

``kinematic`` runs the firmware world (:func:`run_swarm`): every module's decisions come from
the module controller ``ggc firmware`` generates for the rule set, compiled with the system C
compiler. The simulator does not import the emitters (docs/architecture.md), so the layer above
installs what writes the firmware files of a rule set (:func:`set_firmware_source`); the
controller built from them is cached on disk (:func:`load_controller`: the same files are never
compiled twice) and in each process (:func:`firmware_controller`). ``kinematic-reference`` and
``kinematic-ps`` run the Python decision logic (:func:`run_world`): the differential reference,
and the thesis's Player/Stage protocol, which the controller does not implement.

A trial is a pure function of (rule set, N, SimParams, seed, KinematicParams) (and, in the
firmware world, of the firmware's files, whose hash the results record): one numpy generator
seeded with ``seed`` drives everything. Time is in seconds of simulated time;
``TrialResult.steps`` counts time steps.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, TypeVar

import numpy as np

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import CONTROLLER_BUILD, FIRMWARE_MISMATCH, NO_C_COMPILER
from ggc.progress import Progress
from ggc.rules.ir import RuleKind, RuleSet
from ggc.sim.kernel.native import _cache_dir, _compiler, _prepare, _write_atomic
from ggc.sim.kinematic.controller import MODE_NAMES, Config, Controller, ControllerError, load_controller
from ggc.sim.kinematic.params import (
    DEFAULT_MAX_SECONDS,
    FIRMWARE_ENGINES,
    FIRMWARE_ONLY,
    REFERENCE_ONLY,
    KinematicParams,
)
from ggc.sim.kinematic.swarm import SwarmWorld
from ggc.sim.kinematic.world import World
from ggc.sim.metrics import Series, TrialResult
from ggc.sim.params import SimParams, check_memory

__all__ = ["KinematicEngine", "KinematicTrialResult", "run_world", "run_swarm", "FirmwareSource",
           "set_firmware_source", "firmware_source", "firmware_controller", "Firmware", "swarm_config",
           "use_firmware_folder", "firmware_folders", "init_worker",
           "REFERENCE_ONLY", "FIRMWARE_ENGINES"]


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


class _Stepped(Protocol):
    """What the trial loop drives: World or SwarmWorld."""

    @property
    def steps(self) -> int: ...

    @property
    def time(self) -> float: ...

    @property
    def completed(self) -> bool: ...

    def step(self) -> None: ...


W = TypeVar("W", bound=_Stepped)


def _check_trial(ruleset: RuleSet, n_modules: int) -> None:
    """ValueError or MemoryError (:func:`check_memory`) for a trial that cannot run."""
    if n_modules < 2:
        raise ValueError(f"a simulation needs at least 2 modules, not {n_modules}")
    if not ruleset.rules:
        raise ValueError("the rule set has no rules")
    check_memory(n_modules * BYTES_PER_MODULE, f"a kinematic world of {n_modules:,} modules")


def _run_steps(w: W, view: _Sampled, params: SimParams, kp: KinematicParams, sampler: _Sampler,
               on_step: Callable[[W], None] | None, progress: Progress | None,
               around: Callable[[Callable[[], None]], None] | None = None) -> None:
    """Step ``w`` until it completes or reaches ``params.max_time``: ``sampler`` takes ``view``
    after set-up and every step, ``on_step`` sees ``w``, ``progress`` follows the world's time
    every :data:`PROGRESS_STEPS` steps and reaches the horizon at the end; ``around(step)``,
    where given, makes each step (to watch what it changes)."""
    max_time = params.max_time if params.max_time is not None else DEFAULT_MAX_SECONDS
    max_steps = int(math.ceil(max_time / kp.dt - 1e-9))
    horizon = int(math.ceil(max_time))
    sampler.take(view)
    if on_step is not None:
        on_step(w)
    while w.steps < max_steps and not w.completed:
        if around is None:
            w.step()
        else:
            around(w.step)
        sampler.take(view)
        if on_step is not None:
            on_step(w)
        if progress is not None and w.steps % PROGRESS_STEPS == 0:
            progress(min(int(w.time), horizon - 1), horizon)
    if progress is not None:
        progress(horizon, horizon)


def run_world(ruleset: RuleSet, n_modules: int, params: SimParams, seed: int,
              kparams: KinematicParams | None = None,
              on_step: Callable[[World], None] | None = None,
              progress: Progress | None = None) -> tuple[KinematicTrialResult, World]:
    """One trial; ``on_step`` (tests, animation) sees the world after set-up and every step;
    ``progress(seconds, max_seconds)`` follows the world's time every :data:`PROGRESS_STEPS`
    steps (and reaches ``max_seconds`` when the trial ends, complete or not)."""
    _check_trial(ruleset, n_modules)
    kp = kparams if kparams is not None else KinematicParams()
    default = KinematicParams()
    odd = [f for f in FIRMWARE_ONLY if getattr(kp, f) != getattr(default, f)]
    if odd:
        raise ValueError(f"the Python world has no {', '.join(odd)} (the firmware world's, engine kinematic)")
    w = World(ruleset, n_modules, kp, seed, params.asa)
    sampler = _Sampler(params.sample_cap)
    _run_steps(w, w, params, kp, sampler, on_step, progress)
    end = round(w.time, 9)
    res = KinematicTrialResult(
        seed=seed, completed=w.completed, time=end if w.completed else None, end_time=end,
        steps=w.steps, applications=_kinds(w.rs, lambda i: int(w.applied[i])), messages_sent=w.messages_sent,
        messages_received=w.messages_received, series=sampler.series(w),
        distance=float(w.distance.sum()), failed_dockings=w.failed_dockings, dockings=w.dockings,
        arena=w.side, embedding=w.emb.source)
    return res, w


#: Writes the firmware files ``ggc firmware`` writes for a rule set: file name → text (the C
#: sources and headers and firmware.json at least, :func:`load_controller`).
FirmwareSource = Callable[[RuleSet], Mapping[str, str]]

_source: list[FirmwareSource] = []
#: How often a seed claims its target's room by radio, with ``seed_room`` (the controller's default).
_CLAIM_PERIOD = Config().claim_period


def set_firmware_source(source: FirmwareSource | None) -> None:
    """Install (or, with None, remove) what writes a rule set's firmware files for the
    ``kinematic`` engine in this process. Worker processes of :func:`ggc.sim.results.run_trials`
    and sweeps get it too (forked, or installed again when spawned)."""
    _source.clear()
    if source is not None:
        _source.append(source)


def firmware_source() -> FirmwareSource | None:
    """What :func:`set_firmware_source` installed, or None."""
    return _source[0] if _source else None


@dataclass(frozen=True, slots=True)
class Firmware:
    """A rule set's compiled controller and the SHA-256 of the firmware files it was built from."""

    controller: Controller
    sha256: str


_built: dict[RuleSet, Firmware] = {}


def firmware_controller(ruleset: RuleSet) -> Firmware:
    """The controller of ``ruleset``'s firmware, built once per process (and compiled once per
    machine: :func:`load_controller`'s cache). The files go into the cache folder
    (``GGC_CACHE_DIR``, else ``~/.cache/ggc``), or a temporary folder when it cannot be written.
    GgcError ``no-c-compiler`` without a C compiler on PATH, ``controller-build`` when it cannot
    be built, and the firmware's own errors (``firmware-too-large``, the layout's)."""
    got = _built.get(ruleset)
    if got is not None:
        return got
    source = firmware_source()
    if source is None:
        raise RuntimeError("the kinematic engine runs the rule set's firmware, and nothing writes it "
                           "in this process: call ggc.sim.kinematic.engine.set_firmware_source("
                           "ggc.experiments.firmware.firmware_files) first, or use the engine "
                           "kinematic-reference")
    # The kinematic engine has no Python twin of the controller: its way out is the reference.
    if _compiler(way_out="or use --engine kinematic-reference (the Python decision logic)") is None:
        raise GgcError(Diagnostic("no C compiler (cc, gcc, clang) on PATH: the kinematic engine runs the "
                                  "module controller compiled from the rule set's firmware", NO_C_COMPILER,
                                  hint="install gcc (or clang), or use --engine kinematic-reference (the "
                                       "Python decision logic)"))
    files = dict(source(ruleset))
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode("utf-8") + b"\0" + files[name].encode("utf-8") + b"\0")
    sha = digest.hexdigest()
    folder = _cache_dir() / "firmware" / sha[:16]
    private: Path | None = None
    try:
        if _prepare(folder) is not None:
            raise OSError("the cache folder cannot be used")
        for name, text in files.items():
            path = folder / name
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                _write_atomic(path, text)
    except OSError:
        # A cache that cannot be written costs a private folder, not the run.
        private = Path(tempfile.mkdtemp(prefix="ggc-firmware-"))
        folder = private
        for name, text in files.items():
            (folder / name).write_text(text, encoding="utf-8")
    try:
        ctl = load_controller(folder)
    except ControllerError as exc:
        raise GgcError(Diagnostic(f"the module controller cannot be built: {exc}", CONTROLLER_BUILD,
                                  hint="use --engine kinematic-reference (the Python decision logic)")) from None
    finally:
        if private is not None:
            shutil.rmtree(private, ignore_errors=True)
    got = Firmware(ctl, sha)
    _built[ruleset] = got
    return got


#: The firmware folders this process runs instead of the files its source writes, by rule set.
_folders: dict[RuleSet, str] = {}


def _behaviour(tables: Any) -> tuple[Any, ...] | None:
    """What of firmware.json a rule set decides: the target, the states' labels and every
    entry but its ports (which come from the layout ``ggc firmware`` was asked for); None when
    ``tables`` does not have that shape."""
    try:
        return (tables.get("target"), [s.get("label") for s in tables.get("states", [])],
                [{k: v for k, v in e.items() if k not in ("own_port", "partner_port")}
                 for e in tables.get("entries", [])])
    except (AttributeError, TypeError):
        return None


def use_firmware_folder(ruleset: RuleSet, folder: str | os.PathLike[str]) -> Firmware:
    """Make the ``kinematic`` engine of this process (and of the worker processes
    :func:`ggc.sim.results.run_trials` starts) run the controller built from ``folder``, a
    ``ggc firmware`` output for ``ruleset`` whose C sources may have been edited, instead of
    the files :func:`set_firmware_source`'s source writes; the SHA-256 recorded is the folder's
    files'. GgcError ``firmware-mismatch`` when the folder lacks a firmware file or its tables
    are another rule set's (the layout's ports may differ), ``controller-build`` when it does
    not build, and :func:`firmware_controller`'s errors."""
    base = Path(folder)
    path = str(base / "firmware.json")
    hint = "write it with ggc firmware FILE -o DIR from the same input (and --target, --frr, --start)"
    try:
        tables = json.loads((base / "firmware.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else "not JSON"
        raise GgcError(Diagnostic(f"--firmware {folder}: no firmware.json of ggc firmware ({why})",
                                  FIRMWARE_MISMATCH, path=path, hint=hint)) from None
    source = firmware_source()
    if source is None:
        raise RuntimeError("use_firmware_folder compares the folder with the rule set's firmware: call "
                           "ggc.sim.kinematic.engine.set_firmware_source first")
    files = source(ruleset)
    ours = json.loads(files["firmware.json"])
    theirs = _behaviour(tables)
    if theirs is None or theirs != _behaviour(ours):
        got = theirs[0] if theirs is not None else None
        count = len(theirs[2]) if theirs is not None else 0
        raise GgcError(Diagnostic(
            f"--firmware {folder}: its tables are not those of target '{ruleset.target.name}' as compiled "
            f"here (the folder's target: {got!r}; {count} entries, this rule set's: {len(ours['entries'])})",
            FIRMWARE_MISMATCH, path=path, hint=hint))
    if _compiler(way_out="or use --engine kinematic-reference (the Python decision logic)") is None:
        raise GgcError(Diagnostic("no C compiler (cc, gcc, clang) on PATH: the kinematic engine runs the "
                                  "module controller compiled from the rule set's firmware", NO_C_COMPILER,
                                  hint="install gcc (or clang)"))
    try:
        ctl = load_controller(base)
    except ControllerError as exc:
        raise GgcError(Diagnostic(f"the module controller of {folder} cannot be built: {exc}", CONTROLLER_BUILD,
                                  path=str(base / "ggc_controller.c"))) from None
    # Over the files the source writes, as firmware_controller's (not layout.json and size.txt;
    # the folder's firmware.json and ggc_rules.* name its input file, the source's do not).
    digest = hashlib.sha256()
    for name in sorted(files):
        try:
            text = (base / name).read_bytes()
        except OSError as exc:
            raise GgcError(Diagnostic(f"--firmware {folder}: {name}: {exc.strerror or exc}", FIRMWARE_MISMATCH,
                                      path=str(base / name), hint=hint)) from None
        digest.update(name.encode("utf-8") + b"\0" + text + b"\0")
    got = Firmware(ctl, digest.hexdigest())
    _built[ruleset] = got
    _folders[ruleset] = str(folder)
    return got


def firmware_folders() -> dict[RuleSet, str]:
    """The folders :func:`use_firmware_folder` installed in this process, by rule set."""
    return dict(_folders)


def init_worker(source: FirmwareSource | None, folders: Mapping[RuleSet, str]) -> None:
    """A spawned worker process's set-up: the firmware source and folders of its parent
    (:func:`ggc.sim.results.worker_setup`; forked workers inherit them)."""
    set_firmware_source(source)
    for rs, folder in folders.items():
        use_firmware_folder(rs, folder)


def swarm_config(params: SimParams, kparams: KinematicParams) -> Config:
    """The controller's run-time parameters for a trial: ASA's from ``params.asa``, the free
    modules' spells, the approach's time-out, the rule rate and the seed room from ``kparams``.
    ValueError when ``kparams`` sets a field of :data:`REFERENCE_ONLY` to another value than its
    default (the firmware world would ignore it)."""
    default = KinematicParams()
    odd = [f for f in REFERENCE_ONLY if getattr(kparams, f) != getattr(default, f)]
    if odd:
        raise ValueError(f"the firmware world has no {', '.join(odd)} (the Python world's, engine "
                         "kinematic-reference)")
    asa = params.asa
    cfg = Config() if asa is None else Config(msi=asa.msi, mpp=asa.mpp, psplit=asa.psplit)
    return dataclasses.replace(
        cfg, wander_time=kparams.wander_time, stationary_time=kparams.stationary_time,
        approach_time=kparams.approach_timeout,
        # rule_rate 0: no communication rule ever fires (a period of about 46 days).
        edge_period=1.0 / kparams.rule_rate if kparams.rule_rate > 0 else 4.0e6,
        claim_period=_CLAIM_PERIOD if kparams.seed_room else None, seed_gap=kparams.seed_gap)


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
              kparams: KinematicParams | None = None, loss: float | None = None, latency: float | None = None,
              on_step: Callable[[SwarmWorld], None] | None = None,
              progress: Progress | None = None) -> tuple[KinematicTrialResult, SwarmWorld]:
    """One trial in which the compiled module controller takes every decision
    (:class:`~ggc.sim.kinematic.swarm.SwarmWorld`, invariants checked every step), with the
    result in the format of :func:`run_world`'s. The controller's parameters come from
    ``params.asa`` and ``kparams`` (:func:`swarm_config`); the radio's loss, latency and range
    are ``kparams``', ``loss`` and ``latency`` (when given) override its two. ``failed_dockings`` counts approaches given up, ``dockings`` construction rules
    applied. ``controller``: the controller built from ``ruleset``'s firmware files
    (:func:`firmware_controller`, :func:`load_controller`; the simulator does not write firmware
    itself, the emitters are a layer above it). ``on_step`` and ``progress`` as in
    :func:`run_world`."""
    _check_trial(ruleset, n_modules)
    kp = kparams if kparams is not None else KinematicParams()
    ctl = controller
    w = SwarmWorld(ctl, n_modules, kp, seed, swarm_config(params, kp), loss=kp.loss if loss is None else loss,
                   latency=kp.latency if latency is None else latency, radio_range=kp.radio_range)
    view = _SwarmView(w)
    sampler = _Sampler(params.sample_cap)
    approach = MODE_NAMES.index("approach")
    failed = 0

    def given_up(step: Callable[[], None]) -> None:
        nonlocal failed
        was = w.mode == approach
        step()
        failed += int((was & (w.mode != approach) & ~(w.link >= 0).any(axis=1)).sum())

    _run_steps(w, view, params, kp, sampler, on_step, progress, given_up)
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
    """2D kinematic simulation (no physics engine); time in seconds. The engine named in
    :data:`FIRMWARE_ENGINES` (``kinematic``) runs the firmware world (:func:`run_swarm` with
    :func:`firmware_controller`), every other name the Python world (:func:`run_world`)."""

    time_unit = "seconds"

    def __init__(self, kparams: KinematicParams | None = None, name: str = "kinematic") -> None:
        self.kparams = kparams if kparams is not None else KinematicParams()
        self.name = name

    #: ``run`` takes a ``progress`` callback for the world's time (:func:`run_world`).
    reports_world_time = True

    @property
    def firmware(self) -> bool:
        """Whether this engine's modules run the compiled controller."""
        return self.name in FIRMWARE_ENGINES

    def run(self, ruleset: RuleSet, n_modules: int, params: SimParams, seed: int,
            progress: Progress | None = None) -> TrialResult:
        if self.firmware:
            ctl = firmware_controller(ruleset).controller
            return run_swarm(ruleset, n_modules, params, seed, ctl, self.kparams, progress=progress)[0]
        return run_world(ruleset, n_modules, params, seed, self.kparams, progress=progress)[0]
