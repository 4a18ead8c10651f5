"""The firmware world's per-step work in native code: ``_world.c`` built at first use with the
system C compiler (cached as the simulation kernel and the controller are,
:mod:`ggc.sim.kernel.native`) and loaded with ctypes.

:class:`NativeWorld` does for a :class:`~ggc.sim.kinematic.swarm.SwarmWorld` what its Python
methods do, in a few calls per step for all modules and no per-module Python: the HAL's inputs
(pose, contacts, latches, the camera), the connectors, the outboxes (wired messages to their
partners), the drive commands (with the line-up of a docking approach), motion (wander,
slide-clear, hold, goto with its path plan and the connectors' guides, leave), the rejection of
moves that overlap or leave the arena, the drives' progress, broadcast expansion, delivery and
the invariant checks. The results are the Python methods' exactly (the same IEEE double
operations in the same order; tests/sim/kinematic/test_native_world.py compares every HAL
input byte of seeded runs). The random numbers are drawn by the world's numpy generator in the
Python methods' order (:func:`~ggc.sim.kinematic.drive.wander_turns`) and passed to C.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import subprocess
import tempfile
import weakref
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ggc.sim.kernel.native import _cache_dir, _compiler, _platform, _prepare, _unsafe_file, _write_atomic
from ggc.sim.kinematic import drive as sw
from ggc.sim.kinematic.collision import _EPS, NEAR, R_DISC
from ggc.sim.kinematic.controller import (
    BROADCAST,
    DRIVE_GOTO,
    DRIVE_HOLD,
    DRIVE_LEAVE,
    DRIVE_STOP,
    DRIVE_WANDER,
    INBOX_MAX,
    RADIO,
    SEEN_MAX,
    STATUS_BUSY,
    STATUS_DONE,
    STATUS_FAILED,
)
from ggc.sim.kinematic.neighbours import ALIGN_TOL
from ggc.sim.kinematic.planning import _PATCH, LOOKAHEAD, PLAN_CLEAR, PLAN_H, PLAN_MARGIN, PLAN_WIDEST

#: A :class:`~ggc.sim.kinematic.swarm.SwarmWorld` (which imports this module).
SwarmWorld = Any

__all__ = ["NativeWorld", "NativeWorldError", "load", "world_source"]

_CFLAGS = ["-O2", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-fast-math"]
_FORMAT = "ggc-world/1"


class NativeWorldError(Exception):
    """The native world cannot be built or loaded (no C compiler, a compiler error)."""


def world_source() -> Path:
    return Path(__file__).with_name("_world.c")


_P = ctypes.c_void_p
_D = ctypes.c_double
_I = ctypes.c_int64


class _Params(ctypes.Structure):
    _fields_ = [(name, _D) for name in (
        "side", "dt", "speed", "turn_rate", "r_disc", "near", "eps", "disc_disc", "disc_box", "box_box",
        "plan_h", "plan_margin", "plan_reach", "plan_clear2", "lookahead", "plan_around", "approach_tol",
        "touch_tol", "align_tol", "approach_offset", "approach_step", "approach_far_tol", "line_half",
        "line_beside", "goto_stuck", "leave_dist", "leave_stuck")] + [(name, _I) for name in (
        "replan_blocked", "patch", "stop", "wander", "hold", "go", "leave", "busy", "done", "failed")] + [
        ("sensor_range", _D), ("fov_half", _D), ("seen_max", _I), ("occlusion", _I)] + [
        ("plan_widest", _D), ("line_far", _D), ("line_k", _I), ("line_legs", _I), ("line_tries", _I)]


class _Layout(ctypes.Structure):
    _fields_ = [(name, _I) for name in ("size", "src_off", "src_w", "dst_off", "dst_w", "port_off")]


def _layout(msg: np.dtype[Any]) -> _Layout:
    """Where a message record's fields lie, read from its dtype by name."""
    f = msg.fields
    assert f is not None
    return _Layout(size=msg.itemsize, src_off=f["src"][1], src_w=f["src"][0].itemsize, dst_off=f["dst"][1],
                   dst_w=f["dst"][0].itemsize, port_off=f["port"][1])


_ARRAYS = ("pos", "th", "box", "alive", "link", "npos", "nth", "nbox", "d_mode", "d_status", "d_o",
           "d_phase", "d_blocked", "d_from", "d_dir", "d_port", "d_goal", "d_stuck", "d_slid", "d_reach",
           "bounced", "d_bends", "d_leg", "d_bend_dir", "d_bend_len")


#: The world's arrays C reads, with their element types.
_KINDS = tuple((name, np.float64) for name in ("pos", "th", "d_goal", "d_stuck", "d_slid", "d_reach")) + tuple(
    (name, np.bool_) for name in ("box", "alive", "bounced")) + tuple(
    (name, np.int64) for name in ("link", "d_mode", "d_status", "d_o", "d_phase", "d_blocked", "d_from",
                                  "d_dir", "d_port", "d_bends", "d_leg", "d_bend_dir")) + (("d_bend_len", np.float64),)


class _Hal(ctypes.Structure):
    _fields_ = [(name, _I) for name in (
        "in_size", "now", "x", "y", "heading", "drive_status", "contact", "latched", "n_seen", "n_in", "seen",
        "seen_size", "rgb", "id", "bearing", "range", "inbox", "out_size", "led", "latch", "arm", "unlatch",
        "camera", "n_out", "outbox", "msg_size", "msg_dst", "msg_port", "drive_new", "drive", "goal_o", "port",
        "goal_x", "goal_y")]


#: The HAL fields C reads or writes, with the widths it reads or writes them with.
_HAL_IN_FIELDS = {"now": "<u4", "x": "<i4", "y": "<i4", "heading": "<i2", "drive_status": "u1", "contact": "u1",
                  "latched": "u1", "n_seen": "u1", "n_in": "u1"}
_SEEN_FIELDS = {"rgb": "<u4", "id": "<u4", "bearing": "<i2", "range": "<u2"}
_HAL_OUT_FIELDS = {"led": "<u4", "latch": "u1", "arm": "u1", "unlatch": "u1", "camera": "u1", "n_out": "u1",
                   "drive_new": "u1", "drive": "u1", "goal_o": "u1", "port": "u1", "goal_x": "<i4", "goal_y": "<i4"}


def _hal(hal_in: np.dtype[Any], hal_out: np.dtype[Any]) -> _Hal:
    """Where the HAL records' fields lie, read from their dtypes by name; a field of another
    width than C's is a :class:`NativeWorldError`."""
    def offsets(dt: np.dtype[Any], want: dict[str, str]) -> dict[str, int]:
        f = dt.fields
        assert f is not None
        for name, kind in want.items():
            if name not in f or f[name][0] != np.dtype(kind):
                raise NativeWorldError(f"the HAL field {name!r} is not {np.dtype(kind)} (a different ggc_hal.h)")
        return {name: int(f[name][1]) for name in want}

    fi, fo = hal_in.fields, hal_out.fields
    assert fi is not None and fo is not None
    seen, msg = fi["seen"][0].base, fo["outbox"][0].base
    m = offsets(msg, {"dst": "<u4", "port": "u1"})
    return _Hal(in_size=hal_in.itemsize, **offsets(hal_in, _HAL_IN_FIELDS), seen=int(fi["seen"][1]),
                seen_size=seen.itemsize, **offsets(seen, _SEEN_FIELDS), inbox=int(fi["inbox"][1]), out_size=hal_out.itemsize,
                **offsets(hal_out, _HAL_OUT_FIELDS), outbox=int(fo["outbox"][1]), msg_size=msg.itemsize,
                msg_dst=m["dst"], msg_port=m["port"])


class _Arrays(ctypes.Structure):
    _fields_ = [("n", _I)] + [(name, _P) for name in _ARRAYS]


_SIGNATURES: dict[str, tuple[Any, list[Any]]] = {
    "gw_new": (_P, [_I]),
    "gw_free": (None, [_P]),
    "gw_commands": (ctypes.c_int, [_P, _P, _P, _P, _P]),
    "gw_motion_begin": (ctypes.c_int, [_P, _P, _P, _P, _P, _P, _P]),
    "gw_motion": (ctypes.c_int, [_P, _P, _P, _P, _I, _P, _P, _P, _P, _P, _P]),
    "gw_inputs": (ctypes.c_int, [_P, _P, _P, _P, ctypes.c_uint32, _P, _P]),
    "gw_camera": (ctypes.c_int, [_P, _P, _P, _P, _P, _P]),
    "gw_connectors": (ctypes.c_int, [_P, _P, _P, _P, _P, _P]),
    "gw_outbox": (ctypes.c_int, [_P, _P, _P, _P, _P, _P]),
    "gw_broken": (ctypes.c_int, [_P, _P, _P, _P, _P, _P, _P]),
    "gw_overlaps": (_I, [_P, _P, _P, _I, _P]),
    "gw_deliver": (None, [_P, _P, _I, _P, _P, _P, _I, _I, _P, _P, _P]),
    "gw_expand": (_I, [_P, _P, _P, _P, _I, _P, _I, _D, _P]),
}


def _ptr(a: npt.NDArray[Any], dtype: Any) -> int:
    """The address of ``a``'s data, which C reads (and may write) as ``dtype`` in place."""
    if a.dtype != np.dtype(dtype) or not a.flags.c_contiguous:
        raise NativeWorldError(f"an array of {a.dtype} (contiguous: {a.flags.c_contiguous}) where C "
                               f"reads contiguous {np.dtype(dtype)}")
    return int(a.ctypes.data)


def _rec(a: npt.NDArray[Any]) -> int:
    """The address of the records of the HAL array ``a`` (its dtype's layout: :func:`_hal`)."""
    if not a.flags.c_contiguous:
        raise NativeWorldError("a HAL array that is not contiguous")
    return int(a.ctypes.data)


#: The loaded libraries by name and by the ``CC`` they were looked up with ("CC=...").
_LOADED: dict[str, ctypes.CDLL] = {}


def load() -> ctypes.CDLL:
    """The native world's library, built into the cache at first use (and looked up once per
    process and ``CC``: a world built later does not hash the source or ask the compiler its
    version again). Raises :class:`NativeWorldError` when there is no C compiler or the build
    fails, or :class:`~ggc.sim.kernel.native.CompilerError` when ``CC`` names no working compiler."""
    this = "CC=" + os.environ.get("CC", "")
    if this in _LOADED:
        return _LOADED[this]
    source = world_source().read_bytes()
    compiler = _compiler()
    if compiler is None:
        raise NativeWorldError("no C compiler (cc, gcc, clang) on PATH: the native world cannot be built "
                               "(set GGC_SIM_PYTHON=1 to run the world's Python methods instead)")
    key = {"format": _FORMAT, "source": hashlib.sha256(source).hexdigest(),
           "compiler": {"path": compiler.path, "args": list(compiler.argv[1:]), "version": compiler.version},
           "flags": list(_CFLAGS), "platform": _platform()}
    name = "ggc_world_" + hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    if name in _LOADED:
        _LOADED[this] = _LOADED[name]
        return _LOADED[name]
    cache = _cache_dir()
    usable = _prepare(cache) is None
    lib_path = cache / f"{name}.so"
    lib = None
    if usable and os.path.lexists(lib_path) and _unsafe_file(lib_path) is None:
        lib = _try_load(lib_path)
    if lib is None:
        folder = cache if usable else Path(tempfile.mkdtemp(prefix="ggc-world-"))
        fd, tmp = tempfile.mkstemp(prefix=".ggc_world_", suffix=".so", dir=folder)
        os.close(fd)
        try:
            proc = subprocess.run([*compiler.argv, *_CFLAGS, "-o", tmp, str(world_source()), "-lm"],
                                  capture_output=True, timeout=300)
            if proc.returncode != 0:
                first = next((ln.strip() for ln in proc.stderr.decode(errors="replace").splitlines() if ln.strip()),
                             f"exit status {proc.returncode}")
                raise NativeWorldError(f"{compiler.path} failed on {world_source().name}: {first}")
            os.chmod(tmp, 0o755)
            lib = _try_load(Path(tmp))
            if lib is None:
                raise NativeWorldError(f"the native world library {compiler.path} built does not load")
            os.replace(tmp, folder / f"{name}.so")
            if usable:
                _write_atomic(folder / f"{name}.json", json.dumps(key, indent=1, sort_keys=True) + "\n")
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    _LOADED[name] = _LOADED[this] = lib
    return lib


def _try_load(path: Path) -> ctypes.CDLL | None:
    try:
        lib = ctypes.CDLL(str(path))
        for fn, (res, args) in _SIGNATURES.items():
            f = getattr(lib, fn)
            f.restype = res
            f.argtypes = args
        return lib
    except (OSError, AttributeError):
        return None


class NativeWorld:
    """The native half of one :class:`~ggc.sim.kinematic.swarm.SwarmWorld` (its path plans live in
    C memory, freed with this object)."""

    def __init__(self, world: SwarmWorld) -> None:
        self.lib = load()
        p = world.p
        self.params = _Params(
            side=world.side, dt=p.dt, speed=p.speed, turn_rate=p.turn_rate, r_disc=R_DISC, near=NEAR, eps=_EPS,
            disc_disc=(2 * R_DISC) ** 2 - _EPS, disc_box=R_DISC ** 2 - _EPS, box_box=1.0 - _EPS,
            plan_h=PLAN_H, plan_margin=PLAN_MARGIN, plan_reach=0.5 + R_DISC + PLAN_CLEAR,
            plan_clear2=(R_DISC + PLAN_CLEAR) ** 2, lookahead=LOOKAHEAD, plan_around=sw.PLAN_AROUND,
            approach_tol=sw.APPROACH_TOL, touch_tol=sw.TOUCH_TOL, align_tol=ALIGN_TOL,
            approach_offset=sw.APPROACH_OFFSET, approach_step=sw.APPROACH_STEP,
            approach_far_tol=sw.APPROACH_FAR + 1e-9, line_half=R_DISC + PLAN_CLEAR,
            line_beside=1.0 - sw.TOUCH_TOL, goto_stuck=sw.GOTO_STUCK, leave_dist=sw.LEAVE_DIST,
            leave_stuck=sw.LEAVE_STUCK, replan_blocked=sw.REPLAN_BLOCKED, patch=_PATCH, stop=DRIVE_STOP,
            wander=DRIVE_WANDER, hold=DRIVE_HOLD, go=DRIVE_GOTO, leave=DRIVE_LEAVE, busy=STATUS_BUSY,
            done=STATUS_DONE, failed=STATUS_FAILED, sensor_range=p.sensor_range, fov_half=p.fov / 2,
            seen_max=SEEN_MAX, occlusion=int(p.occlusion),
            # the corridor line-up and the growing plan window (SwarmWorld._corridor, _plan)
            plan_widest=PLAN_WIDEST, line_far=sw.LINE_FAR, line_k=int(round(sw.LINE_FAR / sw.APPROACH_STEP)),
            line_legs=sw.LINE_LEGS, line_tries=sw.LINE_TRIES)
        ctx = self.lib.gw_new(world.n)
        if not ctx:
            raise MemoryError("the native world's context")
        self.ctx: int = ctx
        # Scratch arrays of the motion calls, and their addresses.
        self._still = np.zeros(world.n, dtype=np.uint8)
        self._busy = np.zeros(world.n, dtype=np.bool_)
        self._wand = np.zeros(world.n, dtype=np.int64)
        self._dirs = np.zeros(world.n, dtype=np.int64)
        self._moved = np.zeros(world.n, dtype=np.float64)
        self._counts = np.zeros(3, dtype=np.int64)
        self._scratch = {name: _ptr(getattr(self, "_" + name), kind) for name, kind in (
            ("still", np.uint8), ("busy", np.bool_), ("wand", np.int64), ("dirs", np.int64), ("moved", np.float64),
            ("counts", np.int64))}
        inbox = world.hal_in.dtype.fields["inbox"]
        self._msg = inbox[0].base
        self._layout = _layout(self._msg)
        self._hal = _hal(world.hal_in.dtype, world.hal_out.dtype)
        self._struct = _Arrays(n=world.n)
        # The structs C reads, passed by reference (built once: they live as long as this object).
        self._par, self._hal_ref, self._msg_ref = (ctypes.byref(self.params), ctypes.byref(self._hal),
                                                   ctypes.byref(self._layout))
        self._a = ctypes.byref(self._struct)
        #: The arrays whose addresses _struct holds, in _KINDS' order (kept alive while it holds them).
        self._held: list[Any] = [None] * len(_KINDS)
        #: The other arrays C reads, by name: the array and its address (looked up again only
        #: when the world holds another array under the name).
        self._known: dict[str, tuple[Any, int]] = {}
        weakref.finalize(self, self.lib.gw_free, ctypes.c_void_p(ctx))

    def _arrays(self, w: SwarmWorld, new: tuple[Any, Any, Any] | None = None) -> Any:
        """The world's arrays for C (a reference to the struct); an address is looked up again
        only when the world holds another array under the name (most are updated in place)."""
        a, held = self._struct, self._held
        for t, (name, kind) in enumerate(_KINDS):
            arr = getattr(w, name)
            if held[t] is not arr:
                setattr(a, name, _ptr(arr, kind))
                held[t] = arr
        if new is not None:
            a.npos, a.nth, a.nbox = _ptr(new[0], np.float64), _ptr(new[1], np.float64), _ptr(new[2], np.bool_)
        return self._a

    def _at(self, w: SwarmWorld, name: str, kind: Any) -> int:
        """The address of the world's array ``name`` (of ``kind``; a HAL array with kind None)."""
        arr = getattr(w, name)
        known = self._known.get(name)
        if known is not None and known[0] is arr:
            return known[1]
        ptr = _rec(arr) if kind is None else _ptr(arr, kind)
        self._known[name] = (arr, ptr)
        return ptr

    def _check(self, rc: int) -> None:
        if rc != 0:
            raise MemoryError("the native world ran out of memory")

    def drive_commands(self, w: SwarmWorld) -> None:
        """SwarmWorld._drive_commands: the new drive commands of the live modules."""
        self._check(self.lib.gw_commands(self.ctx, self._par, self._arrays(w), self._hal_ref,
                                         self._at(w, "hal_out", None)))

    def move(self, w: SwarmWorld) -> None:
        """SwarmWorld._move and _progress: every module's motion, the rejected moves reverted; the
        random numbers drawn as the Python method draws them (the wanderers' turns, then one
        random axis at a time for the squares that slide clear)."""
        pos, th, box = w.pos.copy(), w.th.copy(), w.box.copy()
        lib, ctx, par, at = self.lib, self.ctx, self._par, self._scratch
        a = self._arrays(w, (pos, th, box))
        self._check(lib.gw_motion_begin(ctx, par, a, at["busy"], at["wand"], at["dirs"], at["counts"]))
        k, randoms = int(self._counts[0]), int(self._counts[1])
        wand, dirs = self._wand[:k], self._dirs[:k]
        turns = sw.wander_turns(w.rng, w.p, w.bounced[wand]) if k else np.zeros(0)
        if randoms:
            for t in np.nonzero(dirs == -1)[0].tolist():
                dirs[t] = int(w.rng.integers(0, 4))
        self._check(lib.gw_motion(ctx, par, a, at["busy"], k, at["wand"], _ptr(turns, np.float64), at["dirs"],
                                  at["still"], at["moved"], self._at(w, "distance", np.float64)))
        w.pos, w.th, w.box = pos, th, box

    def inputs(self, w: SwarmWorld) -> None:
        """SwarmWorld._fill_inputs but the messages (_deliver): the clock, the poses, the drive
        status, contacts, latched ports and the camera's sightings, in hal_in; n_in 0."""
        now = int(round(w.time * 1000.0)) & 0xFFFFFFFF
        self._check(self.lib.gw_inputs(self.ctx, self._par, self._arrays(w), self._hal_ref, now,
                                       self._at(w, "hal_in", None), self._at(w, "hal_out", None)))

    def camera(self, w: SwarmWorld) -> None:
        """SwarmWorld._camera: n_seen and the seen slots of hal_in."""
        self._check(self.lib.gw_camera(self.ctx, self._par, self._arrays(w), self._hal_ref,
                                       self._at(w, "hal_in", None), self._at(w, "hal_out", None)))

    def connectors(self, w: SwarmWorld) -> None:
        """SwarmWorld._connectors: the latches opened and closed as hal_out asks (link, made)."""
        self._check(self.lib.gw_connectors(self.ctx, self._par, self._arrays(w), self._hal_ref,
                                           self._at(w, "hal_out", None), self._at(w, "made", np.bool_)))

    def outbox(self, w: SwarmWorld) -> tuple[int, npt.NDArray[Any], npt.NDArray[Any]] | None:
        """SwarmWorld._outbox: how many messages the live modules sent, the wired ones addressed
        to the latched partners at their facing ports, and the radio ones. None where a latch
        has no way back (a one-sided latch: the Python method fails on it as it does)."""
        counts, at = self._counts, self._scratch["counts"]
        args = (self._hal_ref, self._arrays(w), self._at(w, "hal_out", None))
        if self.lib.gw_outbox(*args, None, None, at) != 0:
            return None
        wired, radio = np.empty(int(counts[1]), dtype=self._msg), np.empty(int(counts[2]), dtype=self._msg)
        if len(wired) or len(radio):
            self.lib.gw_outbox(*args, _rec(wired), _rec(radio), at)
        return int(counts[0]), wired, radio

    def broken(self, w: SwarmWorld, before: npt.NDArray[np.int64]) -> bool:
        """Whether the world breaks an invariant SwarmWorld._check_world checks (``before``: the
        latches the modules saw this step)."""
        return bool(self.lib.gw_broken(self.ctx, self._par, self._arrays(w), _ptr(before, np.int64),
                                       self._at(w, "made", np.bool_), _ptr(w.state, np.int64),
                                       self._at(w, "ledger", np.int64)))

    def overlapping_pairs(self, w: SwarmWorld) -> list[tuple[int, int]]:
        """collision.overlapping_pairs over the live modules, in module ids, ascending."""
        pairs = np.zeros((16, 2), dtype=np.int64)
        args = (self.ctx, self._par, self._arrays(w))
        found = int(self.lib.gw_overlaps(*args, len(pairs), _ptr(pairs, np.int64)))
        if found > len(pairs):
            pairs = np.zeros((found, 2), dtype=np.int64)
            found = int(self.lib.gw_overlaps(*args, len(pairs), _ptr(pairs, np.int64)))
        if found < 0:
            raise MemoryError("the native world ran out of memory")
        return [(int(a), int(b)) for a, b in pairs[:found].tolist()]

    def deliver(self, w: SwarmWorld, due: list[npt.NDArray[Any]]) -> None:
        """SwarmWorld._deliver of the queued parts ``due`` into inboxes that gw_inputs emptied:
        every message in one pass, in the order queued, copied straight into its receiver's
        inbox (no concatenation, no sort)."""
        cnt = np.zeros(w.n, dtype=np.int64)
        tally = self._counts
        tally[:] = 0
        at = (self._at(w, "alive", np.bool_), self._at(w, "link", np.int64), RADIO, INBOX_MAX,
              self._at(w, "hal_in", None), _ptr(cnt, np.int64), self._scratch["counts"])
        for part in due:
            if not len(part):
                continue
            part = np.ascontiguousarray(part, dtype=self._msg)
            self.lib.gw_deliver(self._msg_ref, self._hal_ref, len(part), _rec(part), *at)
        w.delivered += int(tally[0])
        w.dropped += int(tally[1])

    def expand(self, w: SwarmWorld, radio: npt.NDArray[Any]) -> npt.NDArray[Any]:
        """SwarmWorld._expand_broadcasts: the unicasts of ``radio``, then for each broadcast in
        turn one copy to every live module within ``radio_range`` of its sender (every live
        module without a range) but the sender, in module order."""
        b = np.ascontiguousarray(radio, dtype=self._msg)
        r = -1.0 if w.radio_range is None else float(w.radio_range)
        args = (self.ctx, self._par, self._arrays(w), self._msg_ref, len(b), _rec(b), BROADCAST, r)
        count = int(self.lib.gw_expand(*args, None))
        self._check(0 if count >= 0 else -1)
        out = np.empty(count, dtype=self._msg)
        if count:
            self._check(0 if self.lib.gw_expand(*args, _rec(out)) == count else -1)
        return out
