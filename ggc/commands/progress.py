"""How the commands show the progress the library reports (:mod:`ggc.progress`): one
implementation for every long command, on tqdm.

``--progress auto`` (the default) shows a tqdm bar on stderr when it is a terminal, once a stage
has taken a second, and off a terminal (a CI log) a plain line every :data:`LOG_INTERVAL`
seconds, with the last line when the stage ends if any was written; ``always`` shows the bar at
once, or off a terminal writes a line every interval and always the last one; ``never`` shows
nothing. Progress goes to stderr only: reports and output files never contain it.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Mapping
from typing import IO, Any

__all__ = ["MODES", "LOG_INTERVAL", "STAGE_UNITS", "add_progress_option", "ProgressLine", "ProgressDisplay"]

MODES = ("auto", "always", "never")
#: Seconds between two progress lines off a terminal.
LOG_INTERVAL = 30.0
#: The units of the library's stages that do not count trials, by the end of their labels
#: (ggc.analyze.solve, ggc.analyze.optimise, ggc.layout.solver, ggc.sim.kinematic.engine).
STAGE_UNITS = {"FRR scan": "FRR", "completion curve": "step", "layout search": "bound", "world time": "s"}


def add_progress_option(p: argparse.ArgumentParser) -> None:
    """Add ``--progress auto|always|never`` to a long command's parser."""
    p.add_argument("--progress", choices=MODES, default="auto",
                   help="progress on stderr: auto (a bar on a terminal after 1 s, a line every "
                        f"{LOG_INTERVAL:g} s in a log), always (the bar at once; in a log also the "
                        "last line), never")


class ProgressLine:
    """The progress of one stage (a :data:`ggc.progress.Progress` callback): a tqdm bar on a
    terminal, periodic plain lines elsewhere. It closes itself when ``done`` reaches ``total``;
    :meth:`close` ends it early (an interrupted stage)."""

    def __init__(self, label: str, mode: str, unit: str = "trial", stream: IO[str] | None = None,
                 interval: float = LOG_INTERVAL, clock: Callable[[], float] = time.monotonic) -> None:
        self.label = label
        self.mode = mode
        self.unit = unit
        self.stream: IO[str] = stream if stream is not None else sys.stderr
        self.interval = interval
        self.clock = clock
        self.terminal = mode != "never" and self.stream.isatty()
        self.start = clock()
        self.last_line: float | None = None
        self.bar: Any = None
        self.state: tuple[int, int] | None = None
        self.first_done: int | None = None
        self.closed = mode == "never"

    def __call__(self, done: int, total: int) -> None:
        if self.closed:
            return
        if self.first_done is None:
            # A resumed stage starts with work already done: the rate counts only this run's.
            self.first_done = done - 1 if done > 0 else 0
        self.state = (done, total)
        if self.terminal:
            self._bar_update(done, total)
        elif self.clock() - (self.last_line if self.last_line is not None else self.start) >= self.interval:
            self._write_line()
        if done >= total:
            self.close()

    def _bar_update(self, done: int, total: int) -> None:
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=self.first_done or 0, desc=self.label,
                            unit=self.unit, file=self.stream, dynamic_ncols=True, leave=True,
                            delay=1.0 if self.mode == "auto" else 0.0, mininterval=0.2)
        self.bar.total = total
        self.bar.update(done - self.bar.n)

    def _write_line(self) -> None:
        from tqdm import tqdm

        assert self.state is not None
        done, total = self.state
        self.last_line = self.clock()
        text = tqdm.format_meter(done, total, self.last_line - self.start, prefix=self.label,
                                 unit=self.unit, ncols=0, initial=self.first_done or 0)
        self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        """End the stage: close the bar, or write the last line off a terminal (when one was
        written before, or with ``always``)."""
        if self.closed:
            return
        self.closed = True
        if self.bar is not None:
            self.bar.close()
        elif not self.terminal and self.state is not None and (
                self.last_line is not None or self.mode == "always"):
            self._write_line()


class ProgressDisplay:
    """The progress of a command's stages (a :data:`ggc.progress.ProgressFactory`): ``display(label)``
    is the :class:`ProgressLine` of a new stage. As a context manager it closes every stage on
    the way out, so that an interrupted bar ends its line before the error message."""

    def __init__(self, mode: str, unit: str = "trial", stream: IO[str] | None = None,
                 interval: float | None = None, units: Mapping[str, str] | None = None,
                 prefix: str = "") -> None:
        self.mode = mode
        self.unit = unit
        self.stream = stream
        self.interval = interval
        #: The unit of a stage by the end of its label, where it is not ``unit``.
        self.units = dict(STAGE_UNITS if units is None else units)
        #: Put before every stage's label (``ggc analyze: ``).
        self.prefix = prefix
        self.lines: list[ProgressLine] = []

    def __call__(self, label: str) -> ProgressLine:
        unit = next((u for end, u in self.units.items() if label.endswith(end)), self.unit)
        interval = self.interval if self.interval is not None else LOG_INTERVAL
        line = ProgressLine(self.prefix + label, self.mode, unit, self.stream, interval)
        self.lines.append(line)
        return line

    def close(self) -> None:
        """Close every stage still open."""
        for line in self.lines:
            line.close()

    def __enter__(self) -> ProgressDisplay:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
