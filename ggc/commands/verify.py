"""``ggc verify``: the command line of the verifier.

Exit status: 0 every property holds (without ``--modules``: for every N from the fewest
modules that form the target); 1 a property fails or the input has a mistake (located);
2 usage error; 3 undecided (a property neither proved for every N nor refuted, or the state
limit stopped an exploration before a verdict). With ``--all-targets`` every target of the file
is verified into one report, and the status is the worst of them.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence

from ggc.commands.argtypes import positive_int
from ggc.commands.common import Subparsers, add_input_options, read_input_file
from ggc.commands.progress import ProgressDisplay, add_progress_option
from ggc.diagnostics import GgcError, SourceFile, UsageError, render_error
from ggc.emit.verify_junit import InputError
from ggc.errorcodes import EXIT_FAIL, EXIT_OK, EXIT_UNDECIDED, EXIT_USAGE
from ggc.output import make_folder, write_output
from ggc.pipeline import rule_set_names
from ggc.progress import ProgressFactory
from ggc.verify.report import Report
from ggc.verify.run import DEFAULT_MAX_STATES, parse_modules, verify_input

__all__ = ["register", "run", "verify_targets", "worst_status"]

#: How bad each status is, for the worst of several runs.
_RANK = {EXIT_OK: 0, EXIT_UNDECIDED: 1, EXIT_FAIL: 2, EXIT_USAGE: 3}


def worst_status(codes: Sequence[int]) -> int:
    """The worst of several exit statuses: 2 usage error > 1 a property fails or an input error >
    3 undecided > 0 (0 for none)."""
    worst = EXIT_OK
    for code in codes:
        if _RANK.get(code, len(_RANK)) > _RANK.get(worst, len(_RANK)):
            worst = code
    return worst


def register(sub: Subparsers) -> None:
    """Add ``ggc verify`` to the subcommands."""
    p = sub.add_parser(
        "verify", help="prove that a rule set assembles its target, for every number of modules",
        description="Decide safety, completion, stability, the single irreversible rule, "
                    "reversibility and lint for every number of modules N from the fewest that "
                    "form the target (exploring explicitly where the proof needs it); with "
                    "--modules, explore every state reachable from those N free modules (up to "
                    "isomorphism) instead. Each FAIL shows the shortest trace.",
        epilog="Exit status: 0 every property holds; 1 a property fails or the input has a mistake; "
               "2 usage error; 3 undecided (not proved for every N, or the state limit stopped "
               "exploration before a verdict).")
    p.add_argument("file", metavar="FILE.gg|rules.json", help="a .gg target (compiled first) or a ggc-rules/1 file")
    p.add_argument("--modules", type=parse_modules, metavar="N|A..B",
                   help="explore these number(s) of modules only (default: prove for every N; where "
                        "that needs an explicit run, it uses the file's 'modules' setting, else the "
                        "target's size)")
    add_input_options(p)
    p.add_argument("--all-targets", action="store_true",
                   help="verify every target of a .gg file, into one report that names each (the "
                        "exit status is the worst of them)")
    p.add_argument("--forward-only", action="store_true",
                   help="drop the reversal rules first (as ggc compile --forward-only does)")
    p.add_argument("--max-states", type=positive_int, default=DEFAULT_MAX_STATES, metavar="K",
                   help=f"stop exploring after K states (default {DEFAULT_MAX_STATES:,}); exit 3 if that "
                        f"leaves a property undecided")
    p.add_argument("--format", choices=("text", "json", "junit"), default="text",
                   help="report format (default: text)")
    p.add_argument("-o", "--output", default="-", metavar="OUT", help="where to write the report (default: stdout)")
    p.add_argument("--trace-dot", metavar="DIR", help="also write each offending state and its trace as Graphviz files")
    p.add_argument("--strict", action="store_true", help="lint findings fail (exit 1) instead of warning")
    p.add_argument("--all-n", action="store_true",
                   help="with --modules, also prove what holds for every N (without --modules, the "
                        "default)")
    p.add_argument("--timing", action="store_true", help="add seconds and states/s to the text report")
    add_progress_option(p)
    p.set_defaults(func=run)


def verify_targets(source: SourceFile, sources: dict[str, SourceFile], args: argparse.Namespace,
                   progress: ProgressFactory | None = None) -> list[Report | InputError]:
    """Verify every target of ``source`` (a rules.json: its one rule set) with the options of
    ``args``, in the file's order: each target's report, or the input error that stopped it
    (a mistake in one target does not stop the others). GgcError when the file itself cannot
    be read."""
    out: list[Report | InputError] = []
    for name in rule_set_names(source):
        try:
            out.append(verify_input(source, name, getattr(args, "frr", None), args.start, args.forward_only,
                                    args.modules, args.max_states, args.strict, args.all_n, progress))
        except GgcError as exc:
            if exc.exit_code != EXIT_FAIL:
                raise
            out.append(InputError(name or source.path, exc.diagnostics[0].message, render_error(exc, sources)))
    return out


def _display(args: argparse.Namespace) -> ProgressDisplay:
    """The progress of each explicit run, in states expanded of those discovered."""
    return ProgressDisplay(args.progress, unit="state", prefix="ggc verify: ")


def _status(res: Report | InputError) -> int:
    return EXIT_FAIL if isinstance(res, InputError) else res.exit_code


def _all_targets(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """``--all-targets``: one report of every target; the worst status."""
    from ggc.emit import verify_json, verify_junit, verify_text

    if args.target is not None:
        raise UsageError("--all-targets verifies every target: drop --target")
    if args.trace_dot is not None:
        raise UsageError("--trace-dot draws the traces of one target: use --target instead of --all-targets")
    source = read_input_file(args, sources)
    with _display(args) as display:
        results = verify_targets(source, sources, args, display)
    code = worst_status([_status(r) for r in results])
    if args.format == "junit":
        text = verify_junit.convert_all(results)
    elif args.format == "json":
        targets = [{"target": r.name, "error": r.message, "diagnostics": r.text} if isinstance(r, InputError)
                   else {"target": r.ruleset.target.name, "report": json.loads(verify_json.convert(r))}
                   for r in results]
        text = json.dumps({"format": "ggc-verify-targets/1", "input": source.path, "targets": targets,
                           "exit_code": code}, indent=2) + "\n"
    else:
        parts = [f"{r.name}: input error\n{r.text}\n" if isinstance(r, InputError)
                 else verify_text.convert(r, timing=args.timing) for r in results]
        verdicts = {EXIT_OK: "PASS", EXIT_FAIL: "FAIL", EXIT_UNDECIDED: "UNDECIDED"}
        summary = ", ".join(f"{r.name if isinstance(r, InputError) else r.ruleset.target.name} "
                            f"{'ERROR' if isinstance(r, InputError) else verdicts[r.exit_code]}" for r in results)
        parts.append(f"all targets of {source.path} ({len(results)}): {summary}\n")
        text = "\n".join(parts)
    write_output(args.output, text)
    return code


def run(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    """Verify ``args.file`` and write the report (and the trace drawings); the report's status."""
    from ggc.emit import verify_dot, verify_json, verify_junit, verify_text

    if args.all_targets:
        return _all_targets(args, sources)
    if args.trace_dot is not None and os.path.exists(args.trace_dot) and not os.path.isdir(args.trace_dot):
        raise UsageError(f"--trace-dot {args.trace_dot}: not a directory")
    try:
        source = read_input_file(args, sources)
        with _display(args) as display:
            rep = verify_input(source, args.target, args.frr, args.start, args.forward_only, args.modules,
                               args.max_states, args.strict, args.all_n, display)
    except GgcError as exc:
        if args.format == "junit" and exc.exit_code == EXIT_FAIL:
            # CI records an input that cannot be verified as an error, not as a missing report.
            write_output(args.output, verify_junit.convert(
                InputError(args.target or args.file, exc.diagnostics[0].message, render_error(exc, sources))))
        raise
    if args.format == "json":
        text = verify_json.convert(rep)
    elif args.format == "junit":
        text = verify_junit.convert(rep)
    else:
        text = verify_text.convert(rep, timing=args.timing)
    write_output(args.output, text)
    if args.trace_dot is not None:
        make_folder(args.trace_dot)
        for name, data in verify_dot.convert(rep).items():
            write_output(os.path.join(args.trace_dot, name), data)
    if args.format != "text" and args.output == "-" and rep.exit_code == EXIT_UNDECIDED:
        sys.stderr.write("ggc verify: the state limit stopped exploration before a verdict; rerun with a "
                         "larger --max-states\n")
    return rep.exit_code
