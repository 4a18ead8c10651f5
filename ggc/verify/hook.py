"""The pre-commit hook: ``python -m ggc.verify.hook FILE…`` verifies each file in turn.

``ggc verify`` takes one file; pre-commit passes every changed one. The exit status is the
worst of the runs (2 input error > 1 a property fails > 3 undecided > 0).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

__all__ = ["main"]

_RANK = {0: 0, 3: 1, 1: 2, 2: 3}


def main(argv: Sequence[str] | None = None) -> int:
    from ggc.cli import main as ggc_main

    args = list(sys.argv[1:] if argv is None else argv)
    # pre-commit appends the file names to the hook's args: the .gg and rules .json files are
    # the inputs, everything else (e.g. --strict, --modules 5..7) is passed to each run.
    files = [a for a in args if a.endswith((".gg", ".json")) and not a.startswith("-")]
    options = [a for a in args if a not in files]
    worst = 0
    for path in files:
        code = ggc_main(["verify", path, "--format", "text", *options])
        if _RANK.get(code, 4) > _RANK.get(worst, 4):
            worst = code
    return worst


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
