"""The properties file (``.props``) that goes with a PRISM export (:mod:`ggc.emit.prism`): the
expected time to the first complete target and the probability of completing within a time
bound, named so that Storm and PRISM report them by name.

The bound is a constant of the file, ``t_within`` (Storm reserves ``T``).
"""

from __future__ import annotations

from ggc.emit._header import comment, generator

__all__ = ["EXPECTED_TIME", "WITHIN", "convert"]

#: The expected time to the first complete target (the reward ``"time"`` accumulated until
#: ``"complete"``).
EXPECTED_TIME = 'R{"time"}=? [ F "complete" ]'
#: The probability of a complete target within ``t_within``.
WITHIN = 'P=? [ F<=t_within "complete" ]'


def convert(within: float, *, model: str | None = None) -> str:
    """The properties ``expected_time`` and ``complete_within`` (within time ``within``) of
    the PRISM model ``model`` (named in the opening comment)."""
    head = comment([f"properties of {model or 'a ggc PRISM export'}, written by {generator()}",
                    "expected_time: expected time to the first complete target",
                    "complete_within: probability of a complete target by time t_within"], "//")
    return "\n".join(head + [f"const double t_within = {float(within)!r};", "",
                             f'"expected_time": {EXPECTED_TIME};',
                             f'"complete_within": {WITHIN};', ""])
