"""The pre-commit hook: ``python -m ggc.commands.hook [OPTIONS] FILE…`` verifies each file in
turn and prints its text report, as ``ggc verify FILE [OPTIONS]`` does.

pre-commit passes every changed .gg and rules.json file; the options (the hook's ``args`` in
``.pre-commit-config.yaml``) apply to each: ``--modules``, ``--max-states``, ``--forward-only``,
``--strict``, ``--all-n``, ``--target`` and ``--start``. The exit status is the worst of the
runs: 2 usage error > 1 a property fails or the input has a mistake > 3 undecided > 0.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ggc.diagnostics import GgcError, SourceFile, render_error
from ggc.errorcodes import EXIT_FAIL, EXIT_OK, EXIT_UNDECIDED, EXIT_USAGE
from ggc.inputs import read_source
from ggc.output import write_output
from ggc.verify.run import DEFAULT_MAX_STATES, parse_modules, verify_input

__all__ = ["main"]

#: How bad each status is, for the worst of several runs.
_RANK = {EXIT_OK: 0, EXIT_UNDECIDED: 1, EXIT_FAIL: 2, EXIT_USAGE: 3}


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m ggc.commands.hook",
                                description="Verify each .gg or rules.json file as ggc verify does.")
    p.add_argument("files", nargs="*", metavar="FILE", help="the .gg and rules.json files to verify")
    p.add_argument("--modules", type=parse_modules, metavar="N|A..B",
                   help="number(s) of modules (default: each file's 'modules' setting, else its size)")
    p.add_argument("--max-states", type=int, default=DEFAULT_MAX_STATES, metavar="K",
                   help=f"stop exploring after K states (default {DEFAULT_MAX_STATES:,})")
    p.add_argument("--forward-only", action="store_true", help="drop the reversal rules first")
    p.add_argument("--strict", action="store_true", help="lint findings fail instead of warning")
    p.add_argument("--all-n", action="store_true", help="also prove what holds for every N >= |V|")
    p.add_argument("--target", metavar="NAME", help="which target of a .gg file")
    p.add_argument("--start", metavar="NODE", help="the leaf growth starts from")
    return p


def _verify(path: str, args: argparse.Namespace) -> int:
    """Verify one file: its report on stdout, or its diagnostics on stderr; its exit status."""
    sources: dict[str, SourceFile] = {}
    try:
        source = sources[path] = read_source(path)
        report = verify_input(source, args.target, None, args.start, args.forward_only, args.modules,
                              args.max_states, args.strict, args.all_n)
    except GgcError as exc:
        sys.stderr.write(render_error(exc, sources) + "\n")
        return exc.exit_code
    from ggc.emit import verify_text

    write_output("-", verify_text.convert(report))
    return report.exit_code


def main(argv: Sequence[str] | None = None) -> int:
    """Verify every file of ``argv`` (default ``sys.argv[1:]``); the worst exit status."""
    parser = _parser()
    try:
        args = parser.parse_intermixed_args(argv)  # options may come before, between or after files
        if args.max_states < 1:
            parser.error(f"argument --max-states: must be at least 1, not {args.max_states}")
    except SystemExit as exc:  # argparse's exit after --help or a usage error
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    worst = EXIT_OK
    for path in args.files:
        code = _verify(path, args)
        if _RANK.get(code, len(_RANK)) > _RANK.get(worst, len(_RANK)):
            worst = code
    return worst


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
