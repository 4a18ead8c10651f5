"""The compiled kernel: ``_kernel.c`` built at first use with the system C compiler, loaded
with ctypes. (It is built at run time, not at install time: a cached build serves every later run.)

The shared library is cached under ``$GGC_CACHE_DIR`` (default ``$XDG_CACHE_HOME/ggc`` or
``~/.cache/ggc``), named by a hash of its key: the source, the compiler's identity (its resolved
path and the first line of ``CC --version``), the flags and the platform. A JSON manifest next to
each library records the key, so that a cached kernel is found without any compiler on PATH. A
folder or library that is not owned by the user or is writable by others is never used: ggc says
so and builds in a private temporary folder instead. A cached library that does not load is
rebuilt in place. ``CC`` set to something that is not a working compiler is an error
(``bad-compiler``). When no compiler works, or ``GGC_SIM_PYTHON=1`` is set, :func:`load` returns
None and the engines use the Python kernel, which gives identical results (only slower).
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import platform
import shlex
import shutil
import stat
import subprocess
import sys
import sysconfig
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import BAD_COMPILER
from ggc.sim.kernel.state import FIELDS, KernelState

__all__ = ["Kernel", "CompilerError", "load", "kernel_source"]

_CFLAGS = ["-O3", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math", "-std=c99"]
_CTYPE: dict[str, Any] = {"i64": ctypes.c_int64, "f64": ctypes.c_double, "rng": ctypes.c_uint64 * 4,
          "*i32": ctypes.POINTER(ctypes.c_int32), "*i64": ctypes.POINTER(ctypes.c_int64),
          "*f64": ctypes.POINTER(ctypes.c_double)}
#: The manifest format next to each cached library.
_MANIFEST_FORMAT = "ggc-kernel/1"


class CompilerError(GgcError):
    """``CC`` names no working C compiler (exit 2, ``bad-compiler``)."""

    def __init__(self, message: str) -> None:
        super().__init__(Diagnostic(message, BAD_COMPILER))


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


def _warn(message: str) -> None:
    # One line on stderr, like every ggc warning (warnings.warn would add a source line).
    sys.stderr.write("ggc: warning: " + " ".join(message.split()) + "\n")
    sys.stderr.flush()


@dataclass(frozen=True, slots=True)
class _Compiler:
    """A C compiler that answers ``--version``: the command to run and what identifies it."""

    argv: tuple[str, ...]
    #: The resolved real path of the executable.
    path: str
    #: The first line of ``--version``'s output.
    version: str
    #: The value of ``CC`` that named it ("" when found on PATH): the user chose it, so its
    #: failing to build the kernel is an error.
    cc: str = ""


def _identify(command: str, cc: str = "") -> _Compiler | None:
    """The compiler ``command`` (a program, possibly with arguments) runs; None if it is not an
    executable that answers ``--version``."""
    try:
        argv = shlex.split(command)
    except ValueError:
        return None
    exe = shutil.which(argv[0]) if argv else None
    if exe is None:
        return None
    try:
        proc = subprocess.run([exe, *argv[1:], "--version"], capture_output=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None
    lines = [ln.strip() for ln in proc.stdout.decode(errors="replace").splitlines() if ln.strip()]
    if proc.returncode != 0 or not lines:
        return None
    return _Compiler((exe, *argv[1:]), os.path.realpath(exe), lines[0], cc)


def _compiler(way_out: str = "or set GGC_SIM_PYTHON=1") -> _Compiler | None:
    """The compiler named by ``CC``, else the first of cc, gcc, clang on PATH; None if there is
    none. Raises :class:`CompilerError` when ``CC`` is set but names no working compiler; its
    message ends with ``way_out``, the caller's alternative to a compiler (the kernel's Python
    twin by default)."""
    cc = os.environ.get("CC", "").strip()
    if cc:
        found = _identify(cc, cc)
        if found is None:
            raise CompilerError(f"CC={cc!r} is not an executable C compiler (it does not answer "
                                f"--version); fix or unset CC, {way_out}")
        return found
    for name in ("cc", "gcc", "clang"):
        found = _identify(name)
        if found is not None:
            return found
    return None


def _platform() -> dict[str, str]:
    return {"system": sys.platform, "machine": platform.machine(),
            "python": sys.implementation.cache_tag or sys.implementation.name,
            "soabi": str(sysconfig.get_config_var("SOABI") or "")}


def _source_hash() -> str:
    return hashlib.sha256(kernel_source().read_bytes()).hexdigest()


def _key(compiler: _Compiler) -> dict[str, Any]:
    """Everything the library depends on: a change in any of it names another cache entry."""
    return {"format": _MANIFEST_FORMAT, "source": _source_hash(),
            "compiler": {"path": compiler.path, "args": list(compiler.argv[1:]),
                         "version": compiler.version},
            "flags": list(_CFLAGS), "platform": _platform()}


def _entry_name(key: dict[str, Any]) -> str:
    return "ggc_kernel_" + hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]


def _unsafe_dir(path: Path) -> str | None:
    """Why ggc must not load from or write into the folder ``path``; None when it is safe: a
    folder (or a symlink to one, both ours) owned by the user and not writable by others."""
    try:
        st = os.lstat(path)
        if stat.S_ISLNK(st.st_mode):
            if st.st_uid != os.getuid():
                return f"it is a symlink owned by uid {st.st_uid}"
            st = os.stat(path)
    except OSError as exc:
        return exc.strerror or str(exc)
    if not stat.S_ISDIR(st.st_mode):
        return "it is not a folder"
    return _not_ours(st)


def _unsafe_file(path: Path) -> str | None:
    """Why ggc must not trust the file ``path``; None when it is a regular file (not a symlink)
    owned by the user and not writable by others."""
    try:
        st = os.lstat(path)
    except OSError as exc:
        return exc.strerror or str(exc)
    if not stat.S_ISREG(st.st_mode):
        return "it is not a regular file"
    return _not_ours(st)


def _not_ours(st: os.stat_result) -> str | None:
    """Why a folder or file with status ``st`` is not the user's alone; None when it is."""
    if st.st_uid != os.getuid():
        return f"it is owned by uid {st.st_uid}, not by this user (uid {os.getuid()})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return "it is writable by other users"
    return None


def _prepare(cache: Path) -> str | None:
    """Create ``cache`` (and its missing parents, private to the user) and check it; why it cannot
    be used, or None."""
    missing = []
    for folder in (cache, *cache.parents):
        if os.path.lexists(folder):
            break
        missing.append(folder)
    try:
        for folder in reversed(missing):
            folder.mkdir(mode=0o700, exist_ok=True)
    except OSError as exc:
        return f"it cannot be created ({exc.strerror or exc})"
    for folder in (*missing, cache):
        reason = _unsafe_dir(folder)
        if reason is not None:
            return reason if folder == cache else f"its parent {folder} is unsafe: {reason}"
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


class _Unavailable(Exception):
    """The C kernel cannot be had here; the message says why (in the fallback warning)."""


_LOADED: dict[str, Kernel | None] = {}


def load() -> Kernel | None:
    """The compiled kernel, building it if needed; None when it cannot be had (with one warning
    line, once per process: the Python kernel gives the same results, much more slowly) or when
    ``GGC_SIM_PYTHON=1``. Raises :class:`CompilerError` when ``CC`` names no working compiler."""
    if os.environ.get("GGC_SIM_PYTHON") == "1":
        return None
    if "k" in _LOADED:
        return _LOADED["k"]
    kernel: Kernel | None
    try:
        kernel = _obtain(_compiler())
    except _Unavailable as exc:
        _warn(f"the C simulation kernel is unavailable: {exc}; using the Python kernel, which gives "
              f"the same results 100-200 times more slowly (install a C compiler or set CC to fix "
              f"this, or set GGC_SIM_PYTHON=1 to silence it)")
        kernel = None
    _LOADED["k"] = kernel
    return kernel


def _obtain(compiler: _Compiler | None) -> Kernel:
    """The kernel from the cache, built there if needed; from a private temporary folder when the
    cache cannot be used. Raises :class:`_Unavailable`."""
    cache = _cache_dir()
    reason = _prepare(cache)
    if reason is None:
        try:
            kernel = _from_cache(cache, compiler)
        except OSError as exc:  # a full disk, a folder turned read-only
            kernel = None
            _warn(f"the kernel cache {cache} cannot be written ({exc.strerror or exc}); building the "
                  f"C kernel in a private temporary folder")
        if kernel is not None:
            return kernel
    else:
        _warn(f"not using the kernel cache {cache}: {reason}; building the C kernel in a private "
              f"temporary folder (fix the folder or set GGC_CACHE_DIR)")
    if compiler is None:
        raise _Unavailable("no C compiler (cc, gcc, clang) on PATH and no usable cached kernel "
                           "for this platform")
    key = _key(compiler)
    try:
        private = Path(tempfile.mkdtemp(prefix="ggc-kernel-"))  # mode 0700, a fresh name
    except OSError as exc:
        raise _Unavailable(f"no private temporary folder: {exc.strerror or exc}") from exc
    try:
        return _build(private, _entry_name(key), compiler, key)
    finally:
        # The loaded library stays mapped; nothing is left for anyone to replace.
        shutil.rmtree(private, ignore_errors=True)


def _from_cache(cache: Path, compiler: _Compiler | None) -> Kernel | None:
    """The cached kernel for ``compiler`` (rebuilt in place when missing or corrupt), or without
    a compiler any cached kernel of this source, flags and platform; None when there is none to
    use."""
    if compiler is None:
        return _any_cached(cache)
    key = _key(compiler)
    name = _entry_name(key)
    lib_path = cache / f"{name}.so"
    if os.path.lexists(lib_path):
        reason = _unsafe_file(lib_path)
        if reason is not None:
            _warn(f"not loading the cached kernel {lib_path}: {reason}; building the C kernel in a "
                  f"private temporary folder (delete the file)")
            return None
        kernel = _try_load(lib_path)
        if kernel is not None:
            if not (cache / f"{name}.json").exists():
                _write_atomic(cache / f"{name}.json", _manifest_text(key))
            return kernel
    return _build(cache, name, compiler, key)


def _any_cached(cache: Path) -> Kernel | None:
    """Any cached kernel whose manifest says it was built from this source with these flags for
    this platform, newest first (used when there is no compiler to name the exact entry)."""
    want = {"format": _MANIFEST_FORMAT, "source": _source_hash(), "flags": list(_CFLAGS),
            "platform": _platform()}
    found = []
    for manifest in cache.glob("ggc_kernel_*.json"):
        lib_path = manifest.with_suffix(".so")
        if _unsafe_file(manifest) is not None:
            continue
        try:
            doc = json.loads(manifest.read_text(encoding="utf-8"))
            mtime = lib_path.stat().st_mtime
        except (OSError, ValueError):
            continue
        if not (isinstance(doc, dict) and all(doc.get(k) == v for k, v in want.items())):
            continue
        reason = _unsafe_file(lib_path)
        if reason is None:
            found.append((mtime, lib_path))
        else:
            _warn(f"not loading the cached kernel {lib_path}: {reason} (delete the file)")
    for _, lib_path in sorted(found, reverse=True):
        kernel = _try_load(lib_path)
        if kernel is not None:
            return kernel
    return None


def _try_load(lib_path: Path) -> Kernel | None:
    """The kernel in ``lib_path``; None when it does not load or lacks the kernel's functions."""
    try:
        return Kernel(ctypes.CDLL(str(lib_path)), lib_path)
    except (OSError, AttributeError):
        return None


def _manifest_text(key: dict[str, Any]) -> str:
    return json.dumps(key, indent=1, sort_keys=True) + "\n"


def _write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=".ggc_kernel_", suffix=".json", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _compile(compiler: _Compiler, out: str) -> str | None:
    """Compile the kernel into ``out``; what went wrong, or None."""
    try:
        proc = subprocess.run([*compiler.argv, *_CFLAGS, "-o", out, str(kernel_source()), "-lm"],
                              capture_output=True, timeout=300)
    except (OSError, subprocess.SubprocessError) as exc:
        return f"{compiler.path} could not be run: {exc}"
    if proc.returncode != 0:
        first = next((ln.strip() for ln in proc.stderr.decode(errors="replace").splitlines()
                      if ln.strip()), f"exit status {proc.returncode}")
        return f"{compiler.path} failed on {kernel_source().name}: {first}"
    return None


def _build(folder: Path, name: str, compiler: _Compiler, key: dict[str, Any]) -> Kernel:
    """Build the kernel into ``folder/name.so`` (replacing what is there atomically) and its
    manifest, and load it. Raises :class:`_Unavailable` when the compiler fails, or
    :class:`CompilerError` when it is the one ``CC`` names."""
    fd, tmp = tempfile.mkstemp(prefix=".ggc_kernel_", suffix=".so", dir=folder)
    os.close(fd)
    try:
        failure = _compile(compiler, tmp)
        kernel = None
        if failure is None:
            # The linker honours the umask; a cached library must not be writable by others.
            os.chmod(tmp, 0o755)
            # Loaded under its temporary name: a library loaded before under the final name (a
            # corrupt one) would be handed back by the dynamic loader instead.
            kernel = _try_load(Path(tmp))
        if kernel is None:
            failure = failure or f"the library {compiler.path} built does not load"
            if compiler.cc:
                raise CompilerError(f"CC={compiler.cc!r} cannot build the C kernel ({failure}); "
                                    f"fix or unset CC, or set GGC_SIM_PYTHON=1")
            raise _Unavailable(failure)
        lib_path = folder / f"{name}.so"
        os.replace(tmp, lib_path)
        kernel.path = lib_path
        _write_atomic(folder / f"{name}.json", _manifest_text(key))
        return kernel
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
