"""The firmware world's per-step work in native code: ``_world.c`` built at first use with the
system C compiler (cached as the simulation kernel and the controller are,
:mod:`ggc.sim.kernel.native`) and loaded with ctypes.

:class:`NativeWorld` does for a :class:`~ggc.sim.kinematic.swarm.SwarmWorld` what its Python
methods do, in a few calls per step for all modules and no per-module Python: the drive
commands (with the line-up of a docking approach), motion (wander, slide-clear, hold, goto with
its path plan and the connectors' guides, leave), the rejection of moves that overlap or leave
the arena, and the drives' progress. The results are the Python methods' exactly (the same IEEE
double operations in the same order; tests/sim/kinematic/test_native_world.py compares every
HAL input byte of seeded runs). The random numbers are drawn by the world's numpy generator in
the Python methods' order, and numpy computes what it computes with its own vector code there
(the wanderers' cos and sin), so that both paths see the same values.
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


class _Arrays(ctypes.Structure):
    _fields_ = [("n", _I)] + [(name, _P) for name in _ARRAYS]


_SIGNATURES: dict[str, tuple[Any, list[Any]]] = {
    "gw_new": (_P, [_I]),
    "gw_free": (None, [_P]),
    "gw_begin": (ctypes.c_int, [_P, _P, _P]),
    "gw_drive": (ctypes.c_int, [_P, _P, _P, _I, _P, _P, _P, _P, _P, _P]),
    "gw_slide_dirs": (ctypes.c_int, [_P, _P, _P, _I, _P, _P]),
    "gw_move": (ctypes.c_int, [_P, _P, _P, _P, _I, _P, _P, _P]),
    "gw_progress": (None, [_P, _P, _P, _P]),
    "gw_contacts": (ctypes.c_int, [_P, _P, _P, _P]),
    "gw_camera": (ctypes.c_int, [_P, _P, _P, _I, _P, _P, _I, _P]),
    "gw_overlaps": (_I, [_P, _P, _P, _I, _P]),
    "gw_deliver": (None, [_P, _I, _P, _P, _P, _I, _I, _P, _I, _P, _P]),
    "gw_expand": (_I, [_P, _P, _P, _P, _I, _P, _D, _P]),
}


def _ptr(a: npt.NDArray[Any], dtype: Any) -> int:
    """The address of ``a``'s data, which C reads (and may write) as ``dtype`` in place."""
    if a.dtype != np.dtype(dtype) or not a.flags.c_contiguous:
        raise NativeWorldError(f"an array of {a.dtype} (contiguous: {a.flags.c_contiguous}) where C "
                               f"reads contiguous {np.dtype(dtype)}")
    return int(a.ctypes.data)


_LOADED: dict[str, ctypes.CDLL] = {}


def load() -> ctypes.CDLL:
    """The native world's library, built into the cache at first use. Raises
    :class:`NativeWorldError` when there is no C compiler or the build fails, or
    :class:`~ggc.sim.kernel.native.CompilerError` when ``CC`` names no working compiler."""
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
    _LOADED[name] = lib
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
        self._still = np.zeros(world.n, dtype=np.uint8)
        inbox = world.hal_in.dtype.fields["inbox"]
        self._msg = inbox[0].base
        self._layout = _layout(self._msg)
        self._inbox_off = int(inbox[1])
        self._struct = _Arrays(n=world.n)
        #: The arrays whose addresses _struct holds (kept alive while it holds them).
        self._held: dict[str, Any] = {}
        weakref.finalize(self, self.lib.gw_free, ctypes.c_void_p(ctx))

    def _arrays(self, w: SwarmWorld, new: tuple[Any, Any, Any] | None = None) -> _Arrays:
        """The world's arrays for C; an address is looked up again only when the world holds
        another array under the name (most are updated in place)."""
        a = self._struct
        for name, kind in _KINDS:
            arr = getattr(w, name)
            if self._held.get(name) is not arr:
                setattr(a, name, _ptr(arr, kind))
                self._held[name] = arr
        if new is not None:
            a.npos, a.nth, a.nbox = _ptr(new[0], np.float64), _ptr(new[1], np.float64), _ptr(new[2], np.bool_)
        return a

    def _check(self, rc: int) -> None:
        if rc != 0:
            raise MemoryError("the native world ran out of memory")

    def drive_commands(self, w: SwarmWorld) -> None:
        """SwarmWorld._drive_commands: the new drive commands of the live modules."""
        out = w.hal_out
        new = np.nonzero((out["drive_new"] == 1) & w.alive)[0]
        if not len(new):
            return
        a = self._arrays(w)
        lib, ctx, par = self.lib, self.ctx, ctypes.byref(self.params)
        self._check(lib.gw_begin(ctx, par, ctypes.byref(a)))
        cols = [np.ascontiguousarray(out[f][new], dtype=np.int64)
                for f in ("drive", "goal_o", "port", "goal_x", "goal_y")]
        self._check(lib.gw_drive(ctx, par, ctypes.byref(a), len(new), _ptr(new, np.int64),
                                 *(_ptr(c, np.int64) for c in cols)))

    def move(self, w: SwarmWorld) -> None:
        """SwarmWorld._move and _progress: every module's motion, the rejected moves reverted."""
        p = w.p
        old_pos = w.pos
        pos, th, box = w.pos.copy(), w.th.copy(), w.box.copy()
        docked = (w.link >= 0).any(axis=1) | ~w.alive
        busy = (w.d_status == STATUS_BUSY) & ~docked
        wand = busy & (w.d_mode == DRIVE_WANDER)
        lib, ctx, par = self.lib, self.ctx, ctypes.byref(self.params)
        a = self._arrays(w, (pos, th, box))
        self._check(lib.gw_begin(ctx, par, ctypes.byref(a)))
        sliding = np.zeros(0, dtype=np.int64)
        dirs = np.zeros(0, dtype=np.int64)
        if wand.any():
            # The wanderers' headings and steps as the Python method draws and computes them.
            sw.wander(w.rng, p, wand, w.th, w.bounced, pos, th, box)
            sliding = np.nonzero(wand & w.box)[0]
            dirs = np.zeros(len(sliding), dtype=np.int64)
            if len(sliding):
                self._check(lib.gw_slide_dirs(ctx, par, ctypes.byref(a), len(sliding), _ptr(sliding, np.int64),
                                              _ptr(dirs, np.int64)))
                for t in np.nonzero(dirs == -1)[0].tolist():
                    dirs[t] = int(w.rng.integers(0, 4))
        self._check(lib.gw_move(ctx, par, ctypes.byref(a), _ptr(busy, np.bool_), len(sliding),
                                _ptr(sliding, np.int64), _ptr(dirs, np.int64), _ptr(self._still, np.uint8)))
        moved = np.hypot(*(pos - old_pos).T)
        w.distance += moved
        w.pos, w.th, w.box = pos, th, box
        a = self._arrays(w)
        lib.gw_progress(par, ctypes.byref(a), _ptr(busy, np.bool_), _ptr(moved, np.float64))

    def contacts(self, w: SwarmWorld) -> npt.NDArray[np.uint8]:
        """SwarmWorld._contacts: bit p of module i, i's own port p touches a square's face."""
        contact = np.zeros(w.n, dtype=np.uint8)
        self._check(self.lib.gw_contacts(self.ctx, ctypes.byref(self.params), ctypes.byref(self._arrays(w)),
                                         _ptr(contact, np.uint8)))
        return contact

    def nearest_seen(self, w: SwarmWorld, looking: npt.NDArray[np.int64], cam: npt.NDArray[np.float64],
                     k: int) -> npt.NDArray[np.int64]:
        """The ``k`` nearest live modules to each camera point ``cam`` within the sensor range
        (``looking``'s own among them), nearest first, -1 past the last: the KD-tree query of
        SwarmWorld._camera; with ``params.occlusion``, none hidden behind a nearer one."""
        idx = np.full((len(looking), k), -1, dtype=np.int64)
        cam = np.ascontiguousarray(cam, dtype=np.float64)
        self._check(self.lib.gw_camera(self.ctx, ctypes.byref(self.params), ctypes.byref(self._arrays(w)),
                                       len(looking), _ptr(looking, np.int64), _ptr(cam, np.float64), k,
                                       _ptr(idx, np.int64)))
        return idx

    def overlapping_pairs(self, w: SwarmWorld) -> list[tuple[int, int]]:
        """collision.overlapping_pairs over the live modules, in module ids, ascending."""
        pairs = np.zeros((16, 2), dtype=np.int64)
        args = (self.ctx, ctypes.byref(self.params), ctypes.byref(self._arrays(w)))
        found = int(self.lib.gw_overlaps(*args, len(pairs), _ptr(pairs, np.int64)))
        if found > len(pairs):
            pairs = np.zeros((found, 2), dtype=np.int64)
            found = int(self.lib.gw_overlaps(*args, len(pairs), _ptr(pairs, np.int64)))
        if found < 0:
            raise MemoryError("the native world ran out of memory")
        return [(int(a), int(b)) for a, b in pairs[:found].tolist()]

    def deliver(self, w: SwarmWorld, due: list[npt.NDArray[Any]]) -> None:
        """SwarmWorld._deliver of the queued parts ``due``: every message in one pass, in the
        order queued, copied straight into its receiver's inbox (no concatenation, no sort)."""
        hin = w.hal_in
        cnt = np.zeros(w.n, dtype=np.int64)
        dropped = np.zeros(1, dtype=np.int64)
        alive, link = _ptr(w.alive, np.bool_), _ptr(w.link, np.int64)
        inbox = int(hin.ctypes.data) + self._inbox_off
        for part in due:
            if not len(part):
                continue
            part = np.ascontiguousarray(part, dtype=self._msg)
            self.lib.gw_deliver(ctypes.byref(self._layout), len(part), int(part.ctypes.data), alive, link, RADIO,
                                INBOX_MAX, inbox, hin.dtype.itemsize, _ptr(cnt, np.int64), _ptr(dropped, np.int64))
        arrived = int(cnt.sum())
        w.dropped += int(dropped[0])
        w.delivered += arrived - int(dropped[0])
        hin["n_in"] = np.minimum(cnt, INBOX_MAX).astype(np.uint8)

    def expand(self, w: SwarmWorld, broadcasts: npt.NDArray[Any]) -> npt.NDArray[Any]:
        """The copies of SwarmWorld._expand_broadcasts: for each broadcast in turn, one to every
        live module within ``radio_range`` of its sender (every live module without a range)
        but the sender, in module order."""
        b = np.ascontiguousarray(broadcasts, dtype=self._msg)
        r = -1.0 if w.radio_range is None else float(w.radio_range)
        args = (self.ctx, ctypes.byref(self.params), ctypes.byref(self._arrays(w)), ctypes.byref(self._layout),
                len(b), int(b.ctypes.data), r)
        count = int(self.lib.gw_expand(*args, None))
        self._check(0 if count >= 0 else -1)
        out = np.empty(count, dtype=self._msg)
        if count:
            self._check(0 if self.lib.gw_expand(*args, int(out.ctypes.data)) == count else -1)
        return out
