"""Reading input files: the counterpart of :mod:`ggc.output`. Every tool reads its .gg and
rules.json files through :func:`read_source`, so a file that cannot be read, or is not text, gets
one located diagnostic whatever command reads it."""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ggc.diagnostics import Diagnostic, GgcError, SourceFile, Span
from ggc.errorcodes import FILE_NOT_FOUND, FILE_UNREADABLE, NOT_UTF8

__all__ = ["read_source"]


#: The largest input file ggc reads (a rules.json of a million modules is about 1.3 GB).
MAX_INPUT_BYTES = 4 * 2**30

#: Within :func:`guarding_inputs`: the files read so far, by (device, inode).
_READ: list[set[tuple[int, int]]] = []


@contextmanager
def guarding_inputs() -> Iterator[None]:
    """While active (a ``ggc`` command runs in it), every file :func:`read_source` reads is
    remembered, and :func:`is_input` tells whether an output path would replace one of them."""
    _READ.append(set())
    try:
        yield
    finally:
        _READ.pop()


def is_input(path: str) -> bool:
    """Whether ``path`` is (a link to) a file read by :func:`read_source` in the innermost
    :func:`guarding_inputs` (False outside one)."""
    if not _READ:
        return False
    try:
        st = os.stat(path)
    except OSError:
        return False
    return (st.st_dev, st.st_ino) in _READ[-1]


def read_source(path: str) -> SourceFile:
    """Read a .gg file as UTF-8 text, or raise a located error saying why it cannot be read."""
    p = Path(path)
    try:
        info = os.stat(path)
        if stat.S_ISREG(info.st_mode) and info.st_size > MAX_INPUT_BYTES:
            raise GgcError(Diagnostic(
                f"'{path}' is {info.st_size / 2**20:,.0f} MiB; ggc reads input files of at most "
                f"{MAX_INPUT_BYTES // 2**20:,} MiB", FILE_UNREADABLE, path=path))
        if not stat.S_ISREG(info.st_mode) and not stat.S_ISDIR(info.st_mode):
            raise GgcError(Diagnostic(
                f"'{path}' is not a regular file (a device, a pipe or a socket); ggc reads .gg and "
                f"rules.json files", FILE_UNREADABLE, path=path,
                hint="save the input to a file first"))
        data = p.read_bytes()
        if _READ:
            _READ[-1].add((info.st_dev, info.st_ino))
    except FileNotFoundError:
        raise GgcError(
            Diagnostic(f"no such file: '{path}'", FILE_NOT_FOUND, path=path,
                       hint="check the path; .gg files are plain text")
        ) from None
    except IsADirectoryError:
        raise GgcError(Diagnostic(f"'{path}' is a directory, not a .gg file", FILE_NOT_FOUND,
                                  path=path)) from None
    except OSError as exc:
        raise GgcError(Diagnostic(f"cannot read '{path}': {exc.strerror}", FILE_UNREADABLE,
                                  path=path)) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise GgcError(
            Diagnostic(
                f"file is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})",
                NOT_UTF8,
                span=Span(path, line, column, line, column + 1),
                hint="save the file as UTF-8",
            ),
            source=SourceFile(path, data.decode("utf-8", errors="replace")),
        ) from None
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\x00" in text:
        offset = text.index("\x00")
        line = text.count("\n", 0, offset) + 1
        column = offset - (text.rfind("\n", 0, offset) + 1) + 1
        raise GgcError(Diagnostic("file is not text (it contains a NUL byte)", NOT_UTF8,
                                  span=Span(path, line, column, line, column + 1)))
    return SourceFile(path, text)
