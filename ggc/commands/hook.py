"""The pre-commit hook: ``python -m ggc.commands.hook [OPTIONS] FILE…`` verifies each file in
turn and prints its text report, exactly as ``ggc verify FILE [OPTIONS]`` does — and a file with
several targets as ``ggc verify FILE --all-targets [OPTIONS]`` does, unless ``--target`` picks one.

pre-commit passes every changed .gg and rules.json file; the options (the hook's ``args`` in
``.pre-commit-config.yaml``) apply to each and are the ones ``ggc verify`` takes for one file's
text report: ``--modules``, ``--max-states``, ``--forward-only``, ``--strict``, ``--all-n``,
``--target``, ``--frr`` and ``--start``. Everything after ``--`` is a file, so a file whose
name starts with ``-`` is passed as ``-- -name.gg``. Each file runs through ggc's own command line (its
error rendering, crash handler and exit statuses). The exit status is the worst of the runs:
2 usage error > 1 a property fails or the input has a mistake > 3 undecided > 0.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ggc.commands.argtypes import positive_int, positive_number
from ggc.commands.main import main as ggc_main
from ggc.commands.verify import worst_status
from ggc.diagnostics import GgcError
from ggc.errorcodes import EXIT_OK, EXIT_USAGE
from ggc.inputs import read_source
from ggc.pipeline import rule_set_names
from ggc.verify.run import DEFAULT_MAX_STATES, parse_modules

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m ggc.commands.hook",
                                description="Verify each .gg or rules.json file as ggc verify does "
                                            "(every target of a file with several).",
                                epilog="Every word after -- is a file, even one that starts with -.")
    p.add_argument("files", nargs="*", metavar="FILE", help="the .gg and rules.json files to verify")
    p.add_argument("--modules", type=parse_modules, metavar="N|A..B",
                   help="number(s) of modules (default: each file's 'modules' setting, else its size)")
    p.add_argument("--max-states", type=positive_int, default=DEFAULT_MAX_STATES, metavar="K",
                   help=f"stop exploring after K states (default {DEFAULT_MAX_STATES:,})")
    p.add_argument("--forward-only", action="store_true", help="drop the reversal rules first")
    p.add_argument("--strict", action="store_true", help="lint findings fail instead of warning")
    p.add_argument("--all-n", action="store_true", help="also prove what holds for every N >= |V|")
    p.add_argument("--target", metavar="NAME", help="which target of a .gg file (default: every one)")
    p.add_argument("--frr", type=positive_number, metavar="M", help="Forward Reaction Rate (overrides the file)")
    p.add_argument("--start", metavar="NODE", help="the leaf growth starts from")
    return p


def _options(args: argparse.Namespace) -> list[str]:
    """The ``ggc verify`` options that ``args`` stands for."""
    out: list[str] = []
    if args.modules is not None:
        out += ["--modules", f"{args.modules[0]}..{args.modules[1]}"]
    if args.max_states != DEFAULT_MAX_STATES:
        out += ["--max-states", str(args.max_states)]
    for flag in ("forward_only", "strict", "all_n"):
        if getattr(args, flag):
            out.append("--" + flag.replace("_", "-"))
    for key in ("target", "frr", "start"):
        if getattr(args, key) is not None:
            out += ["--" + key, str(getattr(args, key))]
    return out


def _several_targets(path: str) -> bool:
    """Whether ``path`` is a .gg file with more than one target (False when it cannot be read
    or parsed: ``ggc verify`` then reports why)."""
    try:
        return len(rule_set_names(read_source(path))) > 1
    except GgcError:
        return False


def main(argv: Sequence[str] | None = None) -> int:
    """Verify every file of ``argv`` (default ``sys.argv[1:]``); the worst exit status."""
    parser = _parser()
    given = list(sys.argv[1:] if argv is None else argv)
    # argparse's intermixed parsing does not honour "--": split there ourselves, so that every
    # word after it is a file even when it starts with "-".
    cut = given.index("--") if "--" in given else len(given)
    try:
        args = parser.parse_intermixed_args(given[:cut])  # options before, between or after files
    except SystemExit as exc:  # argparse's exit after --help or a usage error
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    args.files += given[cut + 1:]
    options = _options(args) + ["--format", "text", "--progress", "never"]
    codes = [EXIT_OK]
    for path in args.files:
        every = args.target is None and _several_targets(path)
        # "--" ends the options: a file name that starts with "-" is still a file.
        codes.append(ggc_main(["verify", *options, *(["--all-targets"] if every else []), "--", path]))
    return worst_status(codes)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
