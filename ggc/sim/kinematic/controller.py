"""The compiled module controller in the kinematic world: the files ``ggc firmware`` writes
(tables and controller, docs/firmware.md) built into a shared library with the system C compiler
and loaded with ctypes, so that one call (``ggc_step_all``) steps every module.

The build is cached as the simulation kernel's is (:mod:`ggc.sim.kernel.native`: the same cache
folder and its ownership checks), named by a hash of the C sources, the compiler's identity, the
flags and the platform. The HAL's structs are numpy record arrays laid out as C lays them out
(:data:`MSG`, :data:`SIGHTING`, :data:`HAL_IN`, :data:`HAL_OUT`); the library's own sizes are
checked against them when it loads.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import NO_PROVENANCE
from ggc.sim.kernel.native import (
    CompilerError,
    _cache_dir,
    _Compiler,
    _compiler,
    _platform,
    _prepare,
    _unsafe_file,
    _write_atomic,
)

__all__ = ["MSG", "SIGHTING", "HAL_IN", "HAL_OUT", "Config", "Controller", "ControllerError",
           "load_controller", "check_assemblable", "RADIO", "BROADCAST", "SEEN_MAX", "INBOX_MAX",
           "OUTBOX_MAX", "DRIVE_STOP", "DRIVE_WANDER", "DRIVE_HOLD", "DRIVE_GOTO", "DRIVE_LEAVE", "DRIVE_CARRY",
           "STATUS_BUSY", "STATUS_DONE", "STATUS_FAILED", "MODE_NAMES"]

RADIO = 4
BROADCAST = 0xFFFFFFFF
SEEN_MAX = 4
INBOX_MAX = 8
OUTBOX_MAX = 8
DRIVE_STOP, DRIVE_WANDER, DRIVE_HOLD, DRIVE_GOTO, DRIVE_LEAVE, DRIVE_CARRY = range(6)
STATUS_BUSY, STATUS_DONE, STATUS_FAILED = range(3)
#: GGC_MODE_* by number.
MODE_NAMES = ("wander", "stationary", "approach", "docked", "decomposing", "leaving")

MSG = np.dtype([("src", "<u4"), ("dst", "<u4"), ("port", "u1"), ("type", "u1"), ("data", "u1", (16,)),
                ("reserved", "<u2")], align=True)
SIGHTING = np.dtype([("rgb", "<u4"), ("id", "<u4"), ("bearing", "<i2"), ("range", "<u2")], align=True)
HAL_IN = np.dtype([("now", "<u4"), ("x", "<i4"), ("y", "<i4"), ("heading", "<i2"),
                   ("drive_status", "u1"), ("contact", "u1"), ("latched", "u1"), ("n_seen", "u1"),
                   ("n_in", "u1"), ("reserved", "u1"), ("seen", SIGHTING, (SEEN_MAX,)),
                   ("inbox", MSG, (INBOX_MAX,))], align=True)
HAL_OUT = np.dtype([("goal_x", "<i4"), ("goal_y", "<i4"), ("led", "<u4"), ("state", "<u2"),
                    ("applied_rule", "<u2"), ("drive_new", "u1"), ("drive", "u1"), ("goal_o", "u1"),
                    ("port", "u1"), ("latch", "u1"), ("arm", "u1"), ("unlatch", "u1"),
                    ("camera", "u1"), ("mode", "u1"), ("applied_role", "u1"), ("applied_port", "u1"),
                    ("n_out", "u1"), ("outbox", MSG, (OUTBOX_MAX,))], align=True)

_CFLAGS = ["-O2", "-fPIC", "-shared", "-std=c99", "-fno-fast-math"]
_FORMAT = "ggc-controller/1"
_SOURCES = ("ggc_controller.c", "ggc_rules.c")
_HEADERS = ("ggc_controller.h", "ggc_hal.h", "ggc_rules.h")


class ControllerError(Exception):
    """The controller cannot be built or loaded (no compiler, a compiler error, a bad layout)."""


class _Config(ctypes.Structure):
    _fields_ = [(name, ctypes.c_uint32) for name in (
        "wander_min", "wander_max", "stationary_min", "stationary_max", "offer_wait",
        "request_retry", "linger", "reserve_time", "approach_time", "lock_time", "edge_period", "msi",
        "claim_period", "seed_gap", "arena_w", "arena_h", "stall_time")] + [
        (name, ctypes.c_uint16) for name in ("destroy_odds", "mpp", "psplit", "max_hops")]


@dataclass(frozen=True, slots=True)
class Config:
    """The controller's run-time parameters (``ggc_config_t``; times in seconds here)."""

    wander_time: tuple[float, float] = (5.0, 20.0)
    stationary_time: tuple[float, float] = (5.0, 20.0)
    offer_wait: float = 2.0
    request_retry: float = 5.0
    #: How long a requester that saw a structure stays by it, asking again.
    linger: float = 20.0
    reserve_time: float = 70.0
    approach_time: float = 60.0
    lock_time: float = 2.0
    #: A rule of weight 1 fires once per ``edge_period`` seconds per pair, on average (the
    #: Python engine's ``rule_rate`` 0.5/s).
    edge_period: float = 2.0
    #: ASA's message sending interval (None: no ASA), propagation and split probabilities.
    msi: float | None = None
    mpp: float = 1.0
    psplit: float = 0.0
    #: Chance that a chosen destroy rule is tried by a structure that is not decomposing.
    destroy_odds: float = 0.04
    max_hops: int = 64
    #: Seed room: a seed claims its target's room by radio every ``claim_period`` seconds (None:
    #: no seed room); targets keep ``seed_gap`` (units) from each other and from the walls of an
    #: arena ``arena`` units square (None: unbounded).
    claim_period: float | None = 5.0
    seed_gap: float = 1.47
    arena: float | None = None
    #: A seed's structure that stays below its largest size this long (s) decomposes, as under
    #: ASA (None: never): two structures that hold every module between them would otherwise
    #: keep shedding and regaining their tips, neither finishing.
    stall_time: float | None = 900.0

    def to_c(self) -> _Config:
        def ms(t: float) -> int:
            return max(0, min(0xFFFFFFFF, int(round(t * 1000.0))))

        def p16(p: float, scale: int) -> int:
            return max(0, min(scale, int(round(p * scale))))

        return _Config(ms(self.wander_time[0]), ms(self.wander_time[1]), ms(self.stationary_time[0]),
                       ms(self.stationary_time[1]), ms(self.offer_wait), ms(self.request_retry), ms(self.linger),
                       ms(self.reserve_time), ms(self.approach_time), ms(self.lock_time),
                       ms(self.edge_period), ms(self.msi) if self.msi is not None else 0,
                       ms(self.claim_period) if self.claim_period is not None else 0, ms(self.seed_gap),
                       ms(self.arena or 0.0), ms(self.arena or 0.0),
                       ms(self.stall_time) if self.stall_time is not None else 0,
                       p16(self.destroy_odds, 65536) if self.destroy_odds < 1 else 65535,
                       p16(self.mpp, 65535), p16(self.psplit, 65535), self.max_hops)


class Controller:
    """A loaded controller library: ``n`` module structs and one step for all of them."""

    def __init__(self, lib: ctypes.CDLL, path: Path, tables: dict[str, Any]) -> None:
        self.lib = lib
        self.path = path
        #: firmware.json's document (the tables the invariant checks read).
        self.tables = tables
        for name in ("ggc_sizeof_module", "ggc_sizeof_in", "ggc_sizeof_out"):
            getattr(lib, name).restype = ctypes.c_uint32
            getattr(lib, name).argtypes = []
        self.module_size = int(lib.ggc_sizeof_module())
        if lib.ggc_sizeof_in() != HAL_IN.itemsize or lib.ggc_sizeof_out() != HAL_OUT.itemsize:
            raise ControllerError(f"the controller's HAL structs are {lib.ggc_sizeof_in()} and "
                                  f"{lib.ggc_sizeof_out()} bytes, not {HAL_IN.itemsize} and "
                                  f"{HAL_OUT.itemsize}: a different ggc_hal.h")
        lib.ggc_init.restype = None
        lib.ggc_init.argtypes = [ctypes.c_void_p, ctypes.c_uint32, ctypes.c_uint32, ctypes.POINTER(_Config)]
        lib.ggc_step_all.restype = None
        lib.ggc_step_all.argtypes = [ctypes.c_uint32, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]

    def init(self, modules: npt.NDArray[np.uint8], seeds: npt.NDArray[np.uint32], config: Config) -> None:
        """``ggc_init`` every module of ``modules`` (``n * module_size`` bytes): ids 0..n-1."""
        cfg = config.to_c()
        base = modules.ctypes.data
        for i, s in enumerate(seeds.tolist()):
            self.lib.ggc_init(base + i * self.module_size, i, int(s), ctypes.byref(cfg))

    def step_all(self, modules: npt.NDArray[np.uint8], hal_in: npt.NDArray[Any], hal_out: npt.NDArray[Any]) -> None:
        """One ``ggc_step_all`` call: every module reads ``hal_in`` and writes ``hal_out``."""
        self.lib.ggc_step_all(len(hal_in), modules.ctypes.data, hal_in.ctypes.data, hal_out.ctypes.data)


def check_assemblable(tables: dict[str, Any]) -> None:
    """Raise a :class:`~ggc.diagnostics.GgcError` (``no-provenance``) naming the first
    construction rule of ``tables`` (firmware.json's document) that the protocol cannot carry
    out, rather than let a world stall on it: a construction without ports (a hand-written rule
    that does not say which target edge it builds, nor its ports), for which the growth point
    cannot compute a docking pose. Joins of two structures (as in grammars/klavins.gg) are
    carried out: the pilot of one structure carries it to the other's offer (docs/firmware.md,
    "Joining two structures")."""
    labels = {int(s["code"]): str(s["label"]) for s in tables.get("states", [])}
    built = [e for e in tables["entries"] if e["action"] == "connect" and not e["connected"] and e["role"] == 0]

    def names(e: dict[str, Any]) -> str:
        return f"{labels.get(int(e['own']), e['own'])} and {labels.get(int(e['partner']), e['partner'])}"

    for e in built:
        if e["own_port"] is None or e["partner_port"] is None:
            raise GgcError(Diagnostic(
                f"rule r{e['rule']} ({names(e)}) has no docking ports: it does not say which target "
                "edge it builds, so the growth point cannot offer a docking pose", NO_PROVENANCE))


_LOADED: dict[str, Controller] = {}
#: The compiler per ``CC`` and ``PATH``, looked up once per process (``cc --version`` is a
#: subprocess, and a controller is loaded for every world a test or a benchmark builds).
_COMPILERS: dict[tuple[str, str], _Compiler | None] = {}


def _compiler_once() -> _Compiler | None:
    key = (os.environ.get("CC", ""), os.environ.get("PATH", ""))
    if key not in _COMPILERS:
        _COMPILERS[key] = _compiler()
    return _COMPILERS[key]


def load_controller(directory: str | Path) -> Controller:
    """The controller built from the firmware files in ``directory`` (``ggc firmware``'s
    output), from the cache when it was built before. Raises :class:`ControllerError`, or
    :class:`~ggc.sim.kernel.native.CompilerError` when ``CC`` names no working compiler."""
    folder = Path(directory)
    try:
        texts = {name: (folder / name).read_bytes() for name in (*_SOURCES, *_HEADERS, "firmware.json")}
    except OSError as exc:
        raise ControllerError(f"{folder} lacks a firmware file: {exc}") from exc
    compiler = _compiler_once()
    if compiler is None:
        raise ControllerError("no C compiler (cc, gcc, clang) on PATH: the controller cannot be built")
    key = {"format": _FORMAT,
           "sources": {n: hashlib.sha256(t).hexdigest() for n, t in sorted(texts.items()) if n != "firmware.json"},
           "compiler": {"path": compiler.path, "args": list(compiler.argv[1:]), "version": compiler.version},
           "flags": list(_CFLAGS), "platform": _platform()}
    name = "ggc_controller_" + hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    if name in _LOADED:
        return _LOADED[name]
    tables = json.loads(texts["firmware.json"].decode("utf-8"))
    cache = _cache_dir()
    lib_path = cache / f"{name}.so"
    ctl: Controller | None = None
    if _prepare(cache) is None and os.path.lexists(lib_path) and _unsafe_file(lib_path) is None:
        ctl = _try_load(lib_path, tables)
    if ctl is None:
        ctl = _build(folder, cache if _prepare(cache) is None else None, name, compiler, key, tables)
    _LOADED[name] = ctl
    return ctl


def _try_load(path: Path, tables: dict[str, Any]) -> Controller | None:
    try:
        return Controller(ctypes.CDLL(str(path)), path, tables)
    except (OSError, AttributeError):
        return None


def _build(src: Path, cache: Path | None, name: str, compiler: _Compiler, key: dict[str, Any],
           tables: dict[str, Any]) -> Controller:
    """Compile into the cache (atomically replacing what is there) or, when the cache cannot be
    used, into a private temporary folder."""
    private = None
    folder = cache
    if folder is None:
        private = Path(tempfile.mkdtemp(prefix="ggc-controller-"))
        folder = private
    fd, tmp = tempfile.mkstemp(prefix=".ggc_controller_", suffix=".so", dir=folder)
    os.close(fd)
    try:
        proc = subprocess.run([*compiler.argv, *_CFLAGS, "-I", str(src), "-o", tmp,
                               *(str(src / s) for s in _SOURCES)], capture_output=True, timeout=300)
        if proc.returncode != 0:
            first = next((ln.strip() for ln in proc.stderr.decode(errors="replace").splitlines() if ln.strip()),
                         f"exit status {proc.returncode}")
            if compiler.cc:
                raise CompilerError(f"CC={compiler.cc!r} cannot build the controller: {first}")
            raise ControllerError(f"{compiler.path} failed on the controller: {first}")
        os.chmod(tmp, 0o755)
        ctl = _try_load(Path(tmp), tables)
        if ctl is None:
            raise ControllerError(f"the controller library {compiler.path} built does not load")
        lib_path = folder / f"{name}.so"
        os.replace(tmp, lib_path)
        ctl.path = lib_path
        if private is None:
            _write_atomic(folder / f"{name}.json", json.dumps(key, indent=1, sort_keys=True) + "\n")
        return ctl
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if private is not None:
            shutil.rmtree(private, ignore_errors=True)
