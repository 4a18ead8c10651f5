"""Writing ggc's outputs: to a file atomically, or to stdout.

Every file ggc writes goes through :func:`write_output`, so that a reader never sees half a file
and a failure leaves no file behind (an existing one stays as it was).
"""

from __future__ import annotations

import errno
import os
import sys
import tempfile
from collections.abc import Iterable, Iterator, Mapping

from ggc.diagnostics import Diagnostic, GgcError
from ggc.errorcodes import OUTPUT_IS_INPUT, OUTPUT_UNWRITABLE
from ggc.inputs import is_input

__all__ = ["write_output", "write_outputs"]


def _chunks(data: bytes | str | Iterable[str]) -> Iterator[bytes]:
    if isinstance(data, bytes):
        yield data
    elif isinstance(data, str):
        yield data.encode("utf-8")
    else:
        for piece in data:
            yield piece.encode("utf-8")


def _unwritable(path: str, exc: OSError) -> GgcError:
    where = "standard output" if path == "-" else f"'{path}'"
    return GgcError(Diagnostic(f"cannot write {where}: {exc.strerror or exc}", OUTPUT_UNWRITABLE,
                               path=None if path == "-" else path,
                               hint="free some space, or write somewhere else with -o"
                               if exc.errno == errno.ENOSPC else None))


def write_output(path: str, data: bytes | str | Iterable[str]) -> None:
    """Write to ``path`` atomically (``-``: stdout): readers see the old file or the whole new
    one, and a failure (including one while ``data`` is still being produced) leaves no file.
    A full disk or any other refusal of the system is a GgcError (``output-unwritable``); a path
    that names one of the command's input files is refused (``output-is-input``)."""
    if path == "-":
        buffer = getattr(sys.stdout, "buffer", None)  # absent when stdout is redirected to a StringIO
        try:
            for piece in _chunks(data):
                if buffer is not None:
                    buffer.write(piece)
                else:
                    sys.stdout.write(piece.decode("utf-8"))
            sys.stdout.flush()
        except BrokenPipeError:
            raise  # the reader left (ggc … | head): the command layer ends quietly
        except OSError as exc:
            raise _unwritable(path, exc) from None
        return
    _check(path)
    if os.path.exists(path) and not os.path.isfile(path):
        # A device or pipe (/dev/null, a FIFO): write through it; renaming over it would replace it.
        try:
            with open(path, "wb") as fh:
                for piece in _chunks(data):
                    fh.write(piece)
        except OSError as exc:
            raise _unwritable(path, exc) from None
        return
    tmp = _temporary(path, data)
    _replace([(tmp, path)])


def write_outputs(files: Mapping[str, bytes | str | Iterable[str]]) -> None:
    """Write several files as one output (firmware's): every file is written in full to a
    temporary beside it before any is renamed into place, so a failure while writing leaves
    every old file as it was, and readers never see old and new files mixed by a half-done run
    (only the renames, one system call each, come after the last byte is written)."""
    for path in files:
        _check(path)
    done: list[tuple[str, str]] = []
    try:
        for path, data in files.items():
            done.append((_temporary(path, data), path))
    except BaseException:
        _discard(done)
        raise
    _replace(done)


def _check(path: str) -> None:
    if path.endswith(("/", os.sep)):
        raise GgcError(Diagnostic(f"cannot write '{path}': it names a folder; give a file name",
                                  OUTPUT_UNWRITABLE, path=path))
    if is_input(path):
        raise GgcError(Diagnostic(f"'{path}' is an input of this command; writing it would replace "
                                  "the input", OUTPUT_IS_INPUT, path=path,
                                  hint="write the output to another file"))
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise GgcError(Diagnostic(f"cannot write '{path}': no such directory '{directory}'",
                                  OUTPUT_UNWRITABLE, path=path))
    if os.path.isdir(path):
        raise GgcError(Diagnostic(f"cannot write '{path}': it is a directory", OUTPUT_UNWRITABLE,
                                  path=path))


def _temporary(path: str, data: bytes | str | Iterable[str]) -> str:
    """``data`` in full in a new temporary file beside ``path``, with the mode a plain open()
    would give; nothing left behind on failure."""
    directory = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=".ggc-", suffix=".tmp", dir=directory)
    except PermissionError:
        raise GgcError(Diagnostic(f"cannot write '{path}': permission denied", OUTPUT_UNWRITABLE,
                                  path=path)) from None
    except OSError as exc:
        raise _unwritable(path, exc) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            for piece in _chunks(data):
                fh.write(piece)
        # mkstemp makes the file private (0600); give it the mode a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
    except BaseException as exc:
        _discard([(tmp, path)])
        if isinstance(exc, OSError):
            raise _unwritable(path, exc) from None
        raise
    return tmp


def _replace(pairs: list[tuple[str, str]]) -> None:
    for k, (tmp, path) in enumerate(pairs):
        try:
            os.replace(tmp, path)
        except BaseException as exc:
            _discard(pairs[k:])
            if isinstance(exc, OSError):
                raise _unwritable(path, exc) from None
            raise


def _discard(pairs: list[tuple[str, str]]) -> None:
    for tmp, _ in pairs:
        try:
            os.unlink(tmp)
        except OSError:
            pass
