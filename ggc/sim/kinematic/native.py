"""The world kernel ``_world.c``: built at first use with the system C compiler (cached as the
simulation kernel's is, :mod:`ggc.sim.kernel.native`) and loaded with ctypes.

:class:`WorldKernel` owns one world's arrays (numpy, listed in :data:`FIELDS` in the order of the
C struct ``World``) and calls the kernel's phases: :meth:`~WorldKernel.sense` fills the HAL
inputs of every module, :meth:`~WorldKernel.act` applies their outputs and moves the world on
by one step. The message queue, the inbox and the path plans live in C-allocated memory that
:meth:`~WorldKernel.close` (or garbage collection) releases.
"""

from __future__ import annotations

import ctypes
import hashlib
import math
import os
import subprocess
import tempfile
import weakref
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ggc.diagnostics import Diagnostic, GgcError
from ggc.sim.kernel.native import _cache_dir, _compiler
from ggc.sim.kernel.rng import seed_rng
from ggc.sim.kinematic.hal import APPROACH_TOL, CAMERA_MAX, LEAVE_MIN, LEAVE_STUCK, MSG, REPLAN_BLOCKED
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.planning import LOOKAHEAD, PLAN_CLEAR, PLAN_H, PLAN_MARGIN

__all__ = ["FIELDS", "WorldKernel", "load_library", "world_source", "CHECK_CODES", "GRID_H"]

#: (name, kind) in the order of the C struct. Kinds: i64/f64 scalars, rng (uint64[4]), ptr (a
#: C-managed pointer), and arrays *f64, *i32, *u16, *u8, *msg.
FIELDS: tuple[tuple[str, str], ...] = (
    ("n", "i64"), ("grid_w", "i64"), ("cam_max", "i64"), ("occlusion", "i64"), ("latency", "i64"),
    ("replan_blocked", "i64"),
    ("side", "f64"), ("dt", "f64"), ("speed", "f64"), ("turn_rate", "f64"), ("turn_noise", "f64"),
    ("sensor_range", "f64"), ("half_fov", "f64"), ("loss", "f64"), ("radio_range", "f64"),
    ("approach_tol", "f64"), ("plan_h", "f64"), ("plan_clear", "f64"), ("plan_margin", "f64"),
    ("lookahead", "f64"), ("leave_min", "f64"), ("leave_stuck", "f64"), ("grid_h", "f64"),
    ("step", "i64"), ("link_version", "i64"),
    ("x", "*f64"), ("y", "*f64"), ("th", "*f64"), ("distance", "*f64"), ("moved", "*f64"),
    ("box", "*u8"), ("alive", "*u8"),
    ("link", "*i32"),
    ("ev", "*i32"), ("n_ev", "i64"),
    ("led", "*u16"),
    ("mode", "*u8"), ("leave_dir", "*u8"),
    ("gx", "*f64"), ("gy", "*f64"), ("gth", "*f64"), ("slid", "*f64"), ("stuck", "*f64"),
    ("blocked", "*i32"),
    ("plan", "*u64"),
    ("flags", "*u8"), ("ports", "*u8"),
    ("cam_on", "*u8"),
    ("cam_n", "*i32"), ("cam_who", "*i32"),
    ("cam_led", "*u16"),
    ("cam_range", "*f64"), ("cam_bearing", "*f64"),
    ("cmd_new", "*u8"), ("cmd_mode", "*u8"), ("cmd_arg", "*u8"), ("cmd_latch", "*u8"),
    ("cmd_x", "*f64"), ("cmd_y", "*f64"), ("cmd_th", "*f64"),
    ("outbox", "*msg"), ("n_out", "i64"), ("out_cap", "i64"),
    ("inbox", "ptr"), ("n_in", "i64"), ("in_cap", "i64"),
    ("in_start", "*i32"),
    ("queue", "ptr"), ("q_head", "i64"), ("q_len", "i64"), ("q_cap", "i64"),
    ("sent", "i64"), ("lost", "i64"), ("undeliverable", "i64"), ("delivered", "i64"),
    ("head", "*i32"), ("next", "*i32"), ("prev", "*i32"), ("cell", "*i32"),
    ("nx", "*f64"), ("ny", "*f64"), ("nth", "*f64"),
    ("nbox", "*u8"), ("mover", "*u8"), ("bad", "*u8"), ("nflags", "*u8"),
    ("list_a", "*i32"), ("list_b", "*i32"),
    ("rng", "rng"),
)

_CTYPE: dict[str, Any] = {
    "i64": ctypes.c_int64, "f64": ctypes.c_double, "rng": ctypes.c_uint64 * 4, "ptr": ctypes.c_void_p,
    "*f64": ctypes.POINTER(ctypes.c_double), "*i32": ctypes.POINTER(ctypes.c_int32),
    "*u16": ctypes.POINTER(ctypes.c_uint16), "*u8": ctypes.POINTER(ctypes.c_uint8),
    "*u64": ctypes.POINTER(ctypes.c_uint64), "*msg": ctypes.c_void_p,
}
_DTYPE = {"*f64": np.float64, "*i32": np.int32, "*u16": np.uint16, "*u8": np.uint8, "*u64": np.uint64}

#: Codes of :meth:`WorldKernel.check`'s findings.
CHECK_CODES = {1: "overlap", 2: "one-sided latch", 3: "latched pair not at facing faces", 4: "outside the arena"}

#: Grid cell side: at least the largest distance at which two footprints interact (2 R_DISC).
GRID_H = 1.5
_CFLAGS = ["-O2", "-fPIC", "-shared", "-std=c99", "-fno-fast-math"]


class _World(ctypes.Structure):
    _fields_ = [(name, _CTYPE[kind]) for name, kind in FIELDS]


def world_source() -> Path:
    return Path(__file__).with_name("_world.c")


class _Library:
    def __init__(self, lib: ctypes.CDLL) -> None:
        p = ctypes.POINTER(_World)
        for name in ("ggc_world_sense", "ggc_world_act"):
            getattr(lib, name).argtypes = [p]
            getattr(lib, name).restype = ctypes.c_int
        lib.ggc_world_place.argtypes = [p]
        lib.ggc_world_place.restype = ctypes.c_int64
        lib.ggc_world_check.argtypes = [p, ctypes.POINTER(ctypes.c_int32), ctypes.c_int64]
        lib.ggc_world_check.restype = ctypes.c_int64
        lib.ggc_world_plan_shape.argtypes = [p, ctypes.c_int64, ctypes.POINTER(ctypes.c_double)]
        lib.ggc_world_plan_shape.restype = ctypes.c_int64
        lib.ggc_world_plan_copy.argtypes = [p, ctypes.c_int64, ctypes.POINTER(ctypes.c_float)]
        lib.ggc_world_plan_copy.restype = None
        lib.ggc_world_drop_plan.argtypes = [p, ctypes.c_int64]
        lib.ggc_world_drop_plan.restype = None
        lib.ggc_world_touching.argtypes = [p, ctypes.c_int64, ctypes.c_int64]
        lib.ggc_world_touching.restype = ctypes.c_int32
        lib.ggc_world_free.argtypes = [p]
        lib.ggc_world_free.restype = None
        self.lib = lib


_LOADED: dict[str, _Library] = {}


def load_library() -> _Library:
    """The compiled world kernel, building it if needed.

    Raises :class:`GgcError` (``kernel-unavailable``) when no C compiler can build it: the
    kinematic engine has no Python fallback for its world.
    """
    if "w" in _LOADED:
        return _LOADED["w"]
    errors: list[str] = []
    for cache in (_cache_dir(), Path(tempfile.gettempdir()) / f"ggc-{os.getuid()}"):
        try:
            lib = _build_and_load(cache, errors)
        except (OSError, subprocess.SubprocessError) as e:
            errors.append(str(e))
            lib = None
        if lib is not None:
            _LOADED["w"] = _Library(lib)
            return _LOADED["w"]
    raise GgcError(Diagnostic(
        "the kinematic engine's world kernel could not be built" + (f": {errors[-1]}" if errors else ""),
        "kernel-unavailable", hint="install a C compiler (cc, gcc or clang), or set CC to one"))


def _build_and_load(cache: Path, errors: list[str]) -> ctypes.CDLL | None:
    cc = _compiler()
    if cc is None:
        errors.append("no C compiler found")
        return None
    src = world_source().read_bytes()
    digest = hashlib.sha256(src + " ".join([cc, *_CFLAGS]).encode()).hexdigest()[:16]
    lib_path = cache / f"ggc_world_{digest}.so"
    if not lib_path.exists():
        cache.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".ggc_world_", suffix=".so", dir=cache)
        os.close(fd)
        try:
            proc = subprocess.run([cc, *_CFLAGS, "-o", tmp, str(world_source()), "-lm"],
                                  capture_output=True, timeout=120)
            if proc.returncode != 0:
                errors.append(proc.stderr.decode(errors="replace").strip()[-500:])
                return None
            os.replace(tmp, lib_path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return ctypes.CDLL(str(lib_path))


def _release(lib: _Library, struct: _World) -> None:
    lib.lib.ggc_world_free(ctypes.byref(struct))


class WorldKernel:
    """The arrays of one world of ``n`` modules in a ``side`` x ``side`` arena, and the kernel's
    calls on them. Attributes are named as in :data:`FIELDS`; ``link``, ``cmd_latch`` are
    ``(n, 4)``, ``cam_*`` sightings ``(n, CAMERA_MAX)``."""

    def __init__(self, n: int, side: float, params: KinematicParams, seed: int) -> None:
        self._lib = load_library()
        self.n = n
        self.side = side
        self.grid_w = int(math.ceil(side / GRID_H)) + 1
        self.cam_max = CAMERA_MAX
        scalars: dict[str, float | int] = {
            "n": n, "grid_w": self.grid_w, "cam_max": CAMERA_MAX, "occlusion": int(params.occlusion),
            "latency": params.latency_steps, "replan_blocked": REPLAN_BLOCKED, "side": side,
            "dt": params.dt, "speed": params.speed, "turn_rate": params.turn_rate,
            "turn_noise": params.turn_noise, "sensor_range": params.sensor_range,
            "half_fov": params.fov / 2, "loss": params.loss,
            "radio_range": -1.0 if params.radio_range is None else params.radio_range,
            "approach_tol": APPROACH_TOL, "plan_h": PLAN_H, "plan_clear": PLAN_CLEAR,
            "plan_margin": PLAN_MARGIN, "lookahead": LOOKAHEAD, "leave_min": LEAVE_MIN,
            "leave_stuck": LEAVE_STUCK, "grid_h": GRID_H, "step": 0}
        shapes = {"link": (n, 4), "cmd_latch": (n, 4), "cam_who": (n, CAMERA_MAX),
                  "cam_led": (n, CAMERA_MAX), "cam_range": (n, CAMERA_MAX),
                  "cam_bearing": (n, CAMERA_MAX), "head": (self.grid_w * self.grid_w,),
                  "in_start": (n + 1,), "ev": (4 * n,), "list_a": (max(n, 64),), "list_b": (max(n, 64),)}
        c = _World()
        self._struct = c
        for name, kind in FIELDS:
            if kind in ("i64", "f64"):
                setattr(c, name, scalars.get(name, 0))
            elif kind == "rng":
                c.rng = (ctypes.c_uint64 * 4)(*seed_rng(seed))
            elif kind == "ptr":
                setattr(c, name, None)
            elif kind == "*msg":
                self.outbox = np.zeros(max(1024, 4 * n), dtype=MSG)
                c.outbox = self.outbox.ctypes.data
                c.out_cap = len(self.outbox)
            else:
                arr = np.zeros(shapes.get(name, (n,)), dtype=_DTYPE[kind])
                setattr(self, name, arr)
                setattr(c, name, arr.ctypes.data_as(_CTYPE[kind]))
        self.link[:] = -1
        self.alive[:] = 1
        self.cam_who[:] = -1
        self._finalizer = weakref.finalize(self, _release, self._lib, c)

    # -- the kernel's phases ----------------------------------------------------------------
    def place(self) -> None:
        """Place every module at random (no two discs overlapping) with a random heading.

        Raises :class:`GgcError` (``arena-too-small``) when a module finds no room in 10,000
        draws."""
        if self._lib.lib.ggc_world_place(ctypes.byref(self._struct)) < 0:
            raise GgcError(Diagnostic(f"cannot place {self.n} modules in a {self.side:g} x {self.side:g} arena",
                                      "arena-too-small", hint="enlarge the arena"))

    def sense(self) -> None:
        """Fill every module's HAL inputs for the step about to run."""
        if self._lib.lib.ggc_world_sense(ctypes.byref(self._struct)):
            raise MemoryError("the world kernel ran out of memory delivering messages")

    def act(self) -> None:
        """Apply every module's HAL outputs and advance the world by one step."""
        if self._lib.lib.ggc_world_act(ctypes.byref(self._struct)):
            raise MemoryError("the world kernel ran out of memory queueing messages")

    def check(self) -> list[tuple[str, int, int]]:
        """The physical invariants violated now, as (what, module, other module or -1)."""
        cap = 64
        buf = np.zeros(3 * cap, dtype=np.int32)
        cnt = int(self._lib.lib.ggc_world_check(ctypes.byref(self._struct),
                                                buf.ctypes.data_as(ctypes.POINTER(ctypes.c_int32)), cap))
        rows = buf[: 3 * min(cnt, cap)].reshape(-1, 3)
        return [(CHECK_CODES[int(code)], int(a), int(b)) for code, a, b in rows]

    # -- messages -----------------------------------------------------------------------------
    @property
    def step(self) -> int:
        """Steps done."""
        return int(self._struct.step)

    @property
    def n_out(self) -> int:
        return int(self._struct.n_out)

    def post(self, src: int, port: int, dst: int, data: bytes) -> None:
        """Put one message in the outbox (sent by the next :meth:`act`)."""
        k = int(self._struct.n_out)
        if k == len(self.outbox):
            grown = np.zeros(2 * len(self.outbox), dtype=MSG)
            grown[:k] = self.outbox
            self.outbox = grown
            self._struct.outbox = grown.ctypes.data
            self._struct.out_cap = len(grown)
        row = self.outbox[k]
        row["src"], row["port"], row["dst"] = src, port, dst
        row["data"] = np.frombuffer(data.ljust(16, b"\0")[:16], dtype=np.uint8)
        self._struct.n_out = k + 1

    def inbox(self) -> npt.NDArray[Any]:
        """The messages delivered by the last :meth:`sense`, grouped by addressee (a copy)."""
        n_in = int(self._struct.n_in)
        if n_in == 0 or not self._struct.inbox:
            return np.zeros(0, dtype=MSG)
        buf = (ctypes.c_char * (n_in * MSG.itemsize)).from_address(self._struct.inbox)
        return np.frombuffer(bytes(buf), dtype=MSG)

    def counters(self) -> dict[str, int]:
        """Messages sent, lost, undeliverable and delivered so far."""
        c = self._struct
        return {"sent": int(c.sent), "lost": int(c.lost), "undeliverable": int(c.undeliverable),
                "delivered": int(c.delivered)}

    # -- plans ----------------------------------------------------------------------------------
    def plan_of(self, i: int) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float32], npt.NDArray[np.float64]] | None:
        """Module i's current path plan as (lattice origin, distances, goal), or None."""
        shape = np.zeros(6)
        if not self._lib.lib.ggc_world_plan_shape(ctypes.byref(self._struct), i,
                                                  shape.ctypes.data_as(ctypes.POINTER(ctypes.c_double))):
            return None
        nx, ny = int(shape[4]), int(shape[5])
        dist = np.zeros((nx, ny), dtype=np.float32)
        self._lib.lib.ggc_world_plan_copy(ctypes.byref(self._struct), i,
                                          dist.ctypes.data_as(ctypes.POINTER(ctypes.c_float)))
        return shape[0:2].copy(), dist, shape[2:4].copy()

    @property
    def link_version(self) -> int:
        """Changes whenever a latch engages or releases."""
        return int(self._struct.link_version)

    def bump_link_version(self) -> None:
        self._struct.link_version += 1

    def latched_pairs(self) -> list[tuple[int, int]]:
        """The pairs the last :meth:`act` latched."""
        e = self.ev[: int(self._struct.n_ev)]
        return [(int(a), int(b)) for a, b in zip(e[0::2], e[1::2])]

    def touching(self, i: int, d: int) -> int:
        """The module touching module i's face d now (-1: none)."""
        return int(self._lib.lib.ggc_world_touching(ctypes.byref(self._struct), i, d))

    def drop_plan(self, i: int) -> None:
        self._lib.lib.ggc_world_drop_plan(ctypes.byref(self._struct), i)

    def close(self) -> None:
        """Release the C-allocated memory now (also done when the kernel is collected)."""
        self._finalizer()

