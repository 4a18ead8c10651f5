"""What the subcommands share: ggc's argument parser, the input and layout options, the one
call of the loader, and the checks of output paths made before the work starts.

A subcommand module offers ``register(subparsers)``, which adds its parser and sets its
:data:`Handler` as the parser's ``func``. A handler raises :class:`~ggc.diagnostics.GgcError`
(:class:`~ggc.diagnostics.UsageError` for a wrong command line) and returns the exit status
otherwise; ``sources`` collects every file read, so that :mod:`ggc.commands.main` can quote the
offending line of a diagnostic.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from typing import Any, TypeAlias

from ggc.commands.argtypes import orientation, positive_number, seconds
from ggc.diagnostics import SourceFile, UsageError
from ggc.errorcodes import EXIT_USAGE, USAGE
from ggc.inputs import read_source
from ggc.layout.model import DEFAULT_OPTIMISE_TIME, DEFAULT_TIMEOUT
from ggc.pipeline import LayoutSettings, Loaded, load
from ggc.plotting import DEFAULT_DPI, MAX_DPI
from ggc.progress import Progress
from ggc.rules.ir import RuleSet

__all__ = [
    "Handler",
    "Subparsers",
    "ArgParser",
    "add_input_options",
    "add_layout_options",
    "layout_settings",
    "read_input_file",
    "load_input",
    "check_directory",
    "add_plot_options",
    "add_dpi_option",
    "command_arguments",
    "check_plot",
    "check_engine",
    "simulation_modules",
]

#: A subcommand's body: the parsed arguments and the files read so far in, the exit status out.
Handler: TypeAlias = Callable[[argparse.Namespace, dict[str, SourceFile]], int]
#: What ``ArgumentParser.add_subparsers`` returns (a private class of argparse).
Subparsers: TypeAlias = Any


class ArgParser(argparse.ArgumentParser):
    """argparse with ggc's usage-error format (``… [usage]``, exit 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        sys.stderr.write(f"{self.prog}: error: {message} [{USAGE}]\n")
        raise SystemExit(EXIT_USAGE)


def add_input_options(p: argparse.ArgumentParser, frr: bool = True, start: bool = True) -> None:
    """The options that pick and adjust a .gg target: --target, and unless turned off --frr and
    --start. A command that reads --frr its own way passes ``frr=False`` and gives it another
    ``dest``."""
    p.add_argument("--target", metavar="NAME", help="which target of a .gg file (default: its only one)")
    if frr:
        p.add_argument("--frr", type=positive_number, metavar="M",
                       help="Forward Reaction Rate: weight of forward rules (overrides the file; default 6)")
    if start:
        p.add_argument("--start", metavar="NODE",
                       help="the leaf growth starts from (overrides the file; default: an end of a "
                            "longest path, which needs the fewest communication rules)")


def add_layout_options(p: argparse.ArgumentParser) -> None:
    """The options that steer the layout search (shared by ``layout`` and ``firmware``)."""
    p.add_argument("--rotate", action="store_true",
                   help="let modules turn by quarter turns (port names are then the module's own); "
                        "by default every module faces north and port names are compass directions")
    p.add_argument("--orient", action="append", type=orientation, default=[], metavar="MODULE=D",
                   help="with --rotate: fix the direction module MODULE's N port faces (repeatable)")
    p.add_argument("--timeout", type=seconds, default=DEFAULT_TIMEOUT, metavar="SECONDS",
                   help=f"time limit for finding a layout (default {DEFAULT_TIMEOUT:g}; 0: no limit)")
    p.add_argument("--optimise-time", type=seconds, default=DEFAULT_OPTIMISE_TIME, metavar="SECONDS",
                   help="time for shrinking the bounding box after the first layout "
                        f"(default {DEFAULT_OPTIMISE_TIME:g}; 0: keep the first layout)")


def layout_settings(args: argparse.Namespace | None = None) -> LayoutSettings:
    """The layout options given (``--timeout 0``: no limit; ``--orient`` without ``--rotate`` is
    a UsageError); without ``args`` the solver's defaults, as ``ggc compile --layout`` uses them."""
    if args is None:
        return LayoutSettings(DEFAULT_TIMEOUT, DEFAULT_OPTIMISE_TIME)
    if args.orient and not args.rotate:
        raise UsageError("--orient needs --rotate: without it every module faces N")
    return LayoutSettings(args.timeout if args.timeout > 0 else None, args.optimise_time, args.rotate,
                          tuple(args.orient))


def read_input_file(args: argparse.Namespace, sources: dict[str, SourceFile]) -> SourceFile:
    """The text of ``args.file``, kept in ``sources`` for the diagnostics that quote it."""
    source = read_source(args.file)
    sources[args.file] = source
    return source


def load_input(args: argparse.Namespace, sources: dict[str, SourceFile],
               layout: LayoutSettings | None = None, progress: Progress | None = None) -> Loaded:
    """``args.file`` loaded with the parser's --target, --frr and --start (those it has), and
    laid out with ``layout``, its search followed by ``progress`` (see :func:`ggc.pipeline.load`)."""
    return load(read_input_file(args, sources), getattr(args, "target", None), getattr(args, "frr", None),
                getattr(args, "start", None), layout, progress)


def check_directory(option: str, path: str) -> None:
    """UsageError unless the directory that ``path`` (the value of ``option``) names a file in
    exists: checked before the work whose result the file will hold."""
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise UsageError(f"{option} {path}: no such directory '{d}'")


def add_plot_options(p: argparse.ArgumentParser, help: str, *flags: str) -> None:
    """Add ``--plot FILE.png|.pdf|.svg`` (or the option named by ``flags``) with ``help``, and
    ``--dpi``; the path is ``args.plot``."""
    p.add_argument(*(flags or ("--plot",)), dest="plot", metavar="FILE.png|.pdf|.svg", help=help)
    add_dpi_option(p)


def add_dpi_option(p: argparse.ArgumentParser) -> None:
    """Add ``--dpi D``, the resolution of the PNG figures a command writes."""
    p.add_argument("--dpi", type=_dpi, default=DEFAULT_DPI, metavar="D",
                   help=f"dots per inch of a PNG figure (default {DEFAULT_DPI}, at most {MAX_DPI}; "
                        "PDF and SVG are vector graphics)")


def _dpi(text: str) -> float | int:
    value = positive_number(text)
    if value > MAX_DPI:
        raise argparse.ArgumentTypeError(f"at most {MAX_DPI}, not {text}")
    return value


def check_plot(path: str) -> None:
    """UsageError unless ``--plot path`` names a .png, .pdf or .svg file in an existing
    directory: checked before the work whose figure it will be."""
    from ggc.plotting import FORMATS, plot_format

    if plot_format(path) is None:
        raise UsageError(f"--plot {path}: a figure is written as {', '.join(f[1:] for f in FORMATS)} "
                         "(name it FILE.png, FILE.pdf or FILE.svg)")
    check_directory("--plot", path)


#: Options that change nothing in a results file: where things are written, how many processes
#: run the trials (the results do not depend on it), what is shown.
_NOT_RECORDED = frozenset({"func", "command", "progress", "quiet", "jobs", "out", "plot", "dpi", "animate"})


def command_arguments(args: argparse.Namespace) -> dict[str, Any]:
    """The options of a parsed command line that determine its results, by name, as a results
    file records them (so that the same run writes the same file wherever it writes it)."""
    return {k: v for k, v in sorted(vars(args).items()) if k not in _NOT_RECORDED}


def check_engine(name: str) -> None:
    """UsageError unless ``--engine name`` names a registered simulation engine."""
    from ggc.sim.engine import engine_names

    if name not in engine_names():
        raise UsageError(f"--engine {name}: no such engine; choose one of {', '.join(engine_names())}")


def simulation_modules(args: argparse.Namespace, rs: RuleSet) -> int:
    """``--modules``, else the file's ``modules`` setting, else the target's size; at least 2."""
    n = args.modules if args.modules is not None else (rs.modules or rs.target.size)
    if n < 2:
        raise UsageError("--modules: a simulation needs at least 2 modules")
    return int(n)
