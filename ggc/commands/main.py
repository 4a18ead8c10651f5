"""``ggc``: the top-level parser, the table of subcommands, and the one place where what a
subcommand raised becomes an exit status (:mod:`ggc.errorcodes`) and a message on stderr.

Exit status: 0 success; 1 the input has a mistake (located diagnostics on stderr; for ``ggc
verify`` also a failing property); 2 usage error; 3 ``ggc verify`` undecided; 70 an internal
error (a bug in ggc); 130 interrupted.
"""

from __future__ import annotations

import argparse
import gc
import os
import signal
import sys
import traceback
from collections.abc import Sequence
from types import ModuleType

from ggc.commands import analyze, draw, experiment, export, firmware, layout, plot, simulate, sweep, verify
from ggc.commands import compile as compile_  # the module, not the builtin
from ggc.commands import run as run_  # (a module named like the handlers' function)
from ggc.commands.common import ArgParser, Handler
from ggc.diagnostics import BUG_REPORT_URL, GgcError, SourceFile, render_error
from ggc.errorcodes import EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE
from ggc.inputs import guarding_inputs
from ggc.version import __version__

__all__ = ["SUBCOMMANDS", "main", "entry"]

#: The subcommands, in the order ``ggc --help`` lists them. Each module's ``register(subparsers)``
#: adds its parser and sets its handler as the parser's ``func``.
SUBCOMMANDS: tuple[ModuleType, ...] = (compile_, draw, verify, simulate, sweep, experiment, export,
                                       layout, firmware, analyze, plot, run_)


def build_parser() -> argparse.ArgumentParser:
    """The parser of the whole command line, every subcommand included."""
    p = ArgParser(prog="ggc", description=(
        "ggc compiles a target tree written in the .gg language into a reversible graph grammar "
        "(RSGP) that self-assembling modules run; it draws, verifies, simulates and analyses such "
        "rule sets, lays the target out on the grid and writes per-module firmware tables."),
        epilog="Documentation: docs/ in the ggc repository. Exit status: 0 ok, 1 input error, "
               "2 usage error, 70 internal error.")
    p.add_argument("--version", action="version", version=f"ggc {__version__}")
    p.add_argument("--memory-limit", metavar="SIZE", type=_size,
                   help="the memory that runs are estimated against before they allocate "
                        "(e.g. 64G; default: this machine's physical memory)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgParser)
    for command in SUBCOMMANDS:
        command.register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run ggc with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    func: Handler | None = getattr(args, "func", None)
    if func is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    sources: dict[str, SourceFile] = {}
    if args.memory_limit is not None:
        from ggc.sim.params import MEMORY_LIMIT_ENV  # (loads numpy: not while building the parser)

        # Through the environment, so that worker processes are held to it too.
        saved = os.environ.get(MEMORY_LIMIT_ENV)
        os.environ[MEMORY_LIMIT_ENV] = str(args.memory_limit)
        try:
            return _run(func, args, sources, argv)
        finally:
            if saved is None:
                del os.environ[MEMORY_LIMIT_ENV]
            else:
                os.environ[MEMORY_LIMIT_ENV] = saved
    return _run(func, args, sources, argv)


def _size(text: str) -> int:
    from ggc.sim.params import parse_size

    try:
        return parse_size(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _run(func: Handler, args: argparse.Namespace, sources: dict[str, SourceFile],
         argv: Sequence[str] | None) -> int:
    # ggc's values are acyclic (frozen dataclasses of tuples): reference counting frees them, and
    # the cycle collector's repeated scans of millions of young objects only cost time.
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        with guarding_inputs():  # no output of this command may replace one of its inputs
            return func(args, sources)
    except GgcError as exc:
        sys.stderr.write(render_error(exc, sources) + "\n")
        return exc.exit_code
    except Terminated:
        sys.stderr.write("ggc: terminated\n")
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        sys.stderr.write("ggc: interrupted\n")
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        try:
            sys.stdout.close()
        except OSError:
            pass
        return EXIT_OK
    except Exception:  # a bug in ggc: say so, and keep what a maintainer needs out of the way
        _report_crash(argv)
        return EXIT_INTERNAL
    finally:
        if gc_was_enabled:
            gc.enable()


def _report_crash(argv: Sequence[str] | None) -> None:
    """Tell the user that the exception being handled is a bug in ggc; put the traceback in a
    ``ggc-crash-*.txt`` file for the bug report."""
    import tempfile

    detail = ""
    try:
        fd, crash = tempfile.mkstemp(prefix="ggc-crash-", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(f"ggc {__version__}\nargv: {list(argv) if argv is not None else sys.argv}\n\n")
            traceback.print_exc(file=fh)
        detail = f" The details are in {crash}."
    except OSError:
        pass
    sys.stderr.write(
        f"ggc: internal error: this is a bug in ggc {__version__}, not in your input.{detail}\n"
        f"Please report it at {BUG_REPORT_URL} with the command line, the input file and "
        f"that file.\n")


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: unwound like Ctrl-C, so every output being written is discarded."""


def _terminate(signum: int, _frame: object) -> None:
    raise Terminated(signum)


def entry() -> None:
    """Console-script entry point. SIGTERM ends the command as Ctrl-C does (nothing half-written
    or temporary is left) with status 128 + 15."""
    signal.signal(signal.SIGTERM, _terminate)
    sys.exit(main())
