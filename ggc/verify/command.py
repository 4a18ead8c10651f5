"""``ggc verify``: the command line of the model checker.

Exit status: 0 every property holds; 1 a property fails or the input has a mistake (located);
2 usage error; 3 the state limit stopped exploration before a verdict.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from ggc.cliutil import UsageError, add_input_options, load_input, positive_int, write_output
from ggc.diagnostics import Diagnostic, GgcError, SourceFile
from ggc.rules.check import check
from ggc.rules.ir import RuleSet
from ggc.verify.report import Report

__all__ = ["register", "run", "parse_modules", "DEFAULT_MAX_STATES", "EXIT_LIMIT"]

EXIT_LIMIT = 3
DEFAULT_MAX_STATES = 5_000_000


def parse_modules(text: str) -> tuple[int, int]:
    """``N`` or ``A..B`` (inclusive) as a range of module counts."""
    parts = text.split("..")
    try:
        if len(parts) == 1:
            lo = hi = int(parts[0])
        elif len(parts) == 2:
            lo, hi = int(parts[0]), int(parts[1])
        else:
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not N or A..B") from None
    if lo < 1 or hi < lo:
        raise argparse.ArgumentTypeError(f"'{text}': need 1 <= A <= B")
    return lo, hi


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "verify", help="prove that a rule set assembles its target (exhaustive model checking)",
        description="Explore every state reachable from N free modules (up to isomorphism) and "
                    "decide safety, completion, stability, the single irreversible rule, "
                    "reversibility and lint. Each FAIL shows the shortest trace.",
        epilog="Exit status: 0 every property holds; 1 a property fails or the input has a mistake; "
               "2 usage error; 3 the state limit stopped exploration before a verdict.")
    p.add_argument("file", metavar="FILE.gg|rules.json", help="a .gg target (compiled first) or a ggc-rules/1 file")
    p.add_argument("--modules", type=parse_modules, metavar="N|A..B",
                   help="number(s) of modules in the environment (default: the file's 'modules' setting, "
                        "else the target's size)")
    add_input_options(p)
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
                   help="also prove what holds for every N >= |V| (counter abstraction with z3)")
    p.add_argument("--timing", action="store_true", help="add seconds and states/s to the text report")
    p.add_argument("--progress", choices=("auto", "always", "never"), default="auto",
                   help="progress on stderr: auto (a terminal, after 1 s), always (after 1 s), never")
    p.set_defaults(func=_cmd_verify)


def _load(args: argparse.Namespace, sources: dict[str, SourceFile]) -> RuleSet:
    rs = load_input(args, sources).ruleset
    bad = [v for v in check(rs) if v.code.startswith("target-") or v.code in ("rule-ids", "weight", "labels")]
    if bad:
        raise GgcError([Diagnostic(f"{v.message}", v.code, path=args.file) for v in bad])
    if args.forward_only:
        rs = rs.without_reversals()
    return rs


class _Progress:
    """A one-line progress bar on stderr, shown once a run takes longer than a second."""

    def __init__(self, mode: str, label: str) -> None:
        self.enabled = mode == "always" or (mode == "auto" and sys.stderr.isatty())
        self.label = label
        self.shown = False

    def __call__(self, expanded: int, discovered: int, seconds: float) -> None:
        if not self.enabled or seconds < 1.0:
            return
        rate = discovered / seconds if seconds > 0 else 0.0
        sys.stderr.write(f"\r{self.label}: {discovered:,} states, {rate:,.0f} states/s, "
                         f"frontier {discovered - expanded:,} ")
        sys.stderr.flush()
        self.shown = True

    def done(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


def run(rs: RuleSet, modules: tuple[int, int] | None = None, max_states: int | None = DEFAULT_MAX_STATES,
        strict: bool = False, all_n: bool = False, input_name: str = "<rules>",
        progress: str = "never") -> Report:
    """Verify a rule set for each N in ``modules`` (default: its ``modules`` setting, else the
    target's size), and with ``all_n`` for every N; a :class:`~ggc.verify.report.Report`."""
    from ggc.verify.alln import prove_all_n
    from ggc.verify.model import Model
    from ggc.verify.properties import verify_run

    default = rs.modules if rs.modules is not None else rs.target.size
    lo, hi = modules if modules is not None else (default, default)
    model = Model(rs)
    runs = []
    for n in range(lo, hi + 1):
        bar = _Progress(progress, f"ggc verify: N = {n}")
        runs.append(verify_run(model, n, max_states, strict, bar))
        bar.done()
    proof = prove_all_n(model) if all_n else None
    return Report(input_name, rs, model, runs, proof, strict, max_states)


def _cmd_verify(args: argparse.Namespace, sources: dict[str, SourceFile]) -> int:
    from ggc.verify.report import dot_files, json_report, junit_report, text_report

    if args.trace_dot is not None and os.path.exists(args.trace_dot) and not os.path.isdir(args.trace_dot):
        raise UsageError(f"--trace-dot {args.trace_dot}: not a directory")
    rs = _load(args, sources)
    t0 = time.perf_counter()
    rep = run(rs, args.modules, args.max_states, args.strict, args.all_n, args.file, args.progress)
    if args.format == "json":
        text = json_report(rep)
    elif args.format == "junit":
        text = junit_report(rep)
    else:
        text = text_report(rep, args.timing)
    write_output(args.output, text)
    if args.trace_dot is not None:
        os.makedirs(args.trace_dot, exist_ok=True)
        for name, data in dot_files(rep).items():
            write_output(os.path.join(args.trace_dot, name), data)
    if args.format != "text" and args.output == "-" and rep.exit_code == EXIT_LIMIT:
        sys.stderr.write("ggc verify: the state limit stopped exploration before a verdict; rerun with a "
                         "larger --max-states\n")
    if args.progress != "never" and time.perf_counter() - t0 > 1.0 and sys.stderr.isatty():
        sys.stderr.write(f"ggc verify: {time.perf_counter() - t0:.1f} s\n")
    return rep.exit_code
