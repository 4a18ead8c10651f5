"""Progress of long library calls, reported through a callback the caller passes in.

A long-running function of the library takes ``progress: Progress | None`` and calls
``progress(done, total)`` each time a unit of its work (a trial, a grid point) finishes; a
function that runs several such stages takes a :data:`ProgressFactory` and asks it for one
callback per stage, by label. The library never prints: how progress is shown (a bar on a
terminal, periodic lines in a log, nothing) is the command layer's choice
(:mod:`ggc.commands.progress`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeAlias

__all__ = ["Progress", "ProgressFactory"]

#: ``progress(done, total)``: ``done`` of ``total`` units of work have finished.
Progress: TypeAlias = Callable[[int, int], None]
#: ``factory(label)``: the :data:`Progress` callback of the stage named ``label``.
ProgressFactory: TypeAlias = Callable[[str], Progress]
