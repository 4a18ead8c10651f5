"""The compiled kernel: ``_kernel.c`` built at first use with the system C compiler, loaded
with ctypes.

The shared library is cached under ``$GGC_CACHE_DIR`` (default ``$XDG_CACHE_HOME/ggc`` or
``~/.cache/ggc``), named by a hash of the source and the compiler command, so an edited kernel
is rebuilt and concurrent processes never load a half-written file. When no compiler works,
or ``GGC_SIM_PYTHON=1`` is set, :func:`load` returns None and the engines use the Python
kernel, which gives identical results (only slower).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path
from typing import Any

from ggc.sim.kernel.state import FIELDS, KernelState

__all__ = ["Kernel", "load", "kernel_source"]

_CFLAGS = ["-O3", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math", "-std=c99"]
_CTYPE: dict[str, Any] = {"i64": ctypes.c_int64, "f64": ctypes.c_double, "rng": ctypes.c_uint64 * 4,
          "*i32": ctypes.POINTER(ctypes.c_int32), "*i64": ctypes.POINTER(ctypes.c_int64),
          "*f64": ctypes.POINTER(ctypes.c_double)}


class _State(ctypes.Structure):
    _fields_ = [(name, _CTYPE[kind]) for name, kind in FIELDS]


def kernel_source() -> Path:
    return Path(__file__).with_name("_kernel.c")


def _cache_dir() -> Path:
    env = os.environ.get("GGC_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ggc"


def _compiler() -> str | None:
    for cc in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cc and shutil.which(cc):
            return cc
    return None


class Kernel:
    """The loaded library and the conversion between :class:`KernelState` and ``State``."""

    def __init__(self, lib: ctypes.CDLL, path: Path) -> None:
        self.lib = lib
        self.path = path
        lib.ggc_thesis_run.argtypes = [ctypes.POINTER(_State), ctypes.c_int64]
        lib.ggc_thesis_run.restype = ctypes.c_int
        lib.ggc_ssa_run.argtypes = [ctypes.POINTER(_State), ctypes.c_double, ctypes.c_int64]
        lib.ggc_ssa_run.restype = ctypes.c_int

    @staticmethod
    def _pack(st: KernelState) -> _State:
        c = _State()
        for name, kind in FIELDS:
            value: Any = getattr(st, name)
            if kind == "rng":
                setattr(c, name, (ctypes.c_uint64 * 4)(*value))
            elif kind.startswith("*"):
                setattr(c, name, value.ctypes.data_as(_CTYPE[kind]))
            else:
                setattr(c, name, value)
        return c

    @staticmethod
    def _unpack(c: _State, st: KernelState) -> None:
        for name, kind in FIELDS:
            if kind == "rng":
                st.rng = [int(x) for x in getattr(c, name)]
            elif not kind.startswith("*"):
                setattr(st, name, getattr(c, name))

    def thesis_run(self, st: KernelState, stop: int) -> int:
        c = self._pack(st)
        rc = int(self.lib.ggc_thesis_run(ctypes.byref(c), stop))
        self._unpack(c, st)
        return rc

    def ssa_run(self, st: KernelState, stop_time: float, max_events: int) -> int:
        c = self._pack(st)
        rc = int(self.lib.ggc_ssa_run(ctypes.byref(c), stop_time, max_events))
        self._unpack(c, st)
        return rc


_LOADED: dict[str, Kernel | None] = {}


def load() -> Kernel | None:
    """The compiled kernel, building it if needed; None when it cannot be had (with a warning,
    once: the Python kernel gives the same results, much more slowly)."""
    if os.environ.get("GGC_SIM_PYTHON") == "1":
        return None
    if "k" in _LOADED:
        return _LOADED["k"]
    kernel: Kernel | None = None
    for cache in (_cache_dir(), Path(tempfile.gettempdir()) / f"ggc-{os.getuid()}"):
        try:
            kernel = _build_and_load(cache)
        except (OSError, subprocess.SubprocessError):
            kernel = None
        if kernel is not None:
            break
    if kernel is None:
        warnings.warn("ggc: the C simulation kernel could not be built (is a C compiler installed?); "
                      "using the Python kernel, which gives the same results 100-200 times more slowly",
                      RuntimeWarning, stacklevel=2)
    _LOADED["k"] = kernel
    return kernel


def _build_and_load(cache: Path) -> Kernel | None:
    cc = _compiler()
    if cc is None:
        return None
    src = kernel_source().read_bytes()
    digest = hashlib.sha256(src + " ".join([cc, *_CFLAGS]).encode()).hexdigest()[:16]
    lib_path = cache / f"ggc_kernel_{digest}.so"
    if not lib_path.exists():
        cache.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".ggc_kernel_", suffix=".so", dir=cache)
        os.close(fd)
        try:
            proc = subprocess.run([cc, *_CFLAGS, "-o", tmp, str(kernel_source()), "-lm"],
                                  capture_output=True, timeout=120)
            if proc.returncode != 0:
                return None
            os.replace(tmp, lib_path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return Kernel(ctypes.CDLL(str(lib_path)), lib_path)
