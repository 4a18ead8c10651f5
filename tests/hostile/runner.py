"""Run hostile cases, each in its own process with a memory bound and a time bound, and say what
each ended in.

A case runs in a child forked from a server process that has already imported ggc and its heavy
dependencies (``multiprocessing``'s forkserver), so a case costs what the command costs, not an
interpreter start. The child runs ``ggc``'s real entry (``main``, or the hook's) with its own
working folder, stdout and stderr, and an address-space limit: a command that tries to allocate
beyond the bound gets a MemoryError, which ggc must turn into a clear message.

The outcomes a case may end in (:data:`ACCEPTABLE`) are the documented ones: success, a
diagnostic (located ``file:line:col: error: … [code]``, or naming a file, or about the command
line), a failing or undecided verdict of ``ggc verify``. Everything else is a bug: an internal
error (exit 70), a traceback, a run past the time bound, a kill.
"""

from __future__ import annotations

import multiprocessing
import os
import re
import resource
import shutil
import stat
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from tests.hostile.cases import HERE, Case

#: Seconds a case may take. Refusals take well under a second on a quiet machine; the bound is
#: generous because CI machines are shared.
TIME_BOUND = 60.0
#: Bytes of address space a case may add to the loaded program (numpy, scipy, z3, lark).
MEMORY_BOUND = 4 * 2**30

ACCEPTABLE = ("success", "located error", "error naming a file", "usage error", "verify: fails",
              "verify: undecided")
BAD = ("internal error", "traceback", "time bound", "killed", "unclear error")

_LOCATED = re.compile(r"^\S.*:\d+:\d+: error: .+ \[[a-z0-9-]+\]$", re.M)
_NAMED = re.compile(r"^\S.*: error: .+ \[[a-z0-9-]+\]$", re.M)


@dataclass(frozen=True, slots=True)
class Outcome:
    case: Case
    status: int | None  #: exit status; None when killed at the time bound
    stdout: str
    stderr: str
    seconds: float
    peak_rss: int  #: bytes, the child's peak resident size (0 when unknown)

    @property
    def kind(self) -> str:
        """What the case ended in: one of :data:`ACCEPTABLE` or :data:`BAD`."""
        # The hook reports each file's diagnostics in its report (stdout) too.
        err = self.stderr + ("\n" + self.stdout if self.case.hook else "")
        if self.status is None:
            return "time bound"
        if "Traceback (most recent call last)" in err:
            return "traceback"
        if self.status == 70 or "ggc: internal error" in err:
            return "internal error"
        if self.status < 0 or self.status > 128:
            return "killed"
        verify = not self.case.hook and "verify" in self.case.argv[:1]
        if self.status == 0:
            return "success"
        if verify and self.status == 3:
            return "verify: undecided"
        if self.status in (1, 2):
            if "[usage]" in err or err.lstrip().startswith("usage:") or "\nusage:" in err:
                return "usage error"
            if _LOCATED.search(err):
                return "located error"
            if _NAMED.search(err):
                return "error naming a file"
            if verify and self.status == 1 and "FAIL" in self.stdout:
                return "verify: fails"
        return "unclear error"

    @property
    def ok(self) -> bool:
        return self.kind in ACCEPTABLE


def _child(argv: list[str], hook: bool, here: str, memory: int) -> None:
    """Run in the forked child: the case's folder, its output files, the bounds (``memory``
    bytes of address space beyond what is loaded), ggc's entry."""
    os.chdir(here)
    out = os.open(os.path.join(here, ".stdout"), os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    err = os.open(os.path.join(here, ".stderr"), os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    os.dup2(out, 1)
    os.dup2(err, 2)
    sys.stdout = open(1, "w", encoding="utf-8", errors="replace", closefd=False)  # noqa: SIM115
    sys.stderr = open(2, "w", encoding="utf-8", errors="replace", closefd=False)  # noqa: SIM115
    sys.stdin = open(os.devnull, encoding="utf-8")  # noqa: SIM115
    # The crash handler keeps its traceback in a temporary file: keep those in the case folder.
    os.environ["TMPDIR"] = here
    tempfile.tempdir = here
    limit = _address_space() + memory
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    status = 99
    try:
        if hook:
            from ggc.commands.hook import main as hook_main
            status = hook_main(argv)
        else:
            from ggc.commands.main import main
            status = main(argv)
    except SystemExit as exc:
        status = exc.code if isinstance(exc.code, int) else 2
    except BaseException:  # noqa: BLE001 - an escaped exception is what the suite looks for
        import traceback
        traceback.print_exc()
        status = 99
    finally:
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        with open(os.path.join(here, ".peak"), "w", encoding="ascii") as fh:
            fh.write(str(peak))
        sys.stdout.flush()
        sys.stderr.flush()
    # The fork server passes the status on, but reports 255 when it loses it (its socket closed
    # under load): the child's own record is what counts.
    with open(os.path.join(here, ".status"), "w", encoding="ascii") as fh:
        fh.write(str(status))
    os._exit(status)


#: Imported once in the fork server: what ggc's commands load, so that a case pays for its own
#: work only.
PRELOAD = ["tests.hostile.runner", "ggc.commands.main", "ggc.commands.hook", "ggc.pipeline",
           "numpy", "scipy.sparse", "scipy.sparse.linalg", "scipy.stats", "z3", "lark"]


def _address_space() -> int:
    with open("/proc/self/status", encoding="ascii") as fh:
        for line in fh:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def _prepare(case: Case, root: Path) -> tuple[str, list[str]]:
    here = Path(tempfile.mkdtemp(prefix="case-", dir=root))
    for name, data in case.files:
        if data is None:
            os.mkfifo(here / name)
        else:
            (here / name).write_bytes(data)
    argv = [a.replace(HERE, str(here)) for a in case.argv]
    return str(here), argv


def run_one(ctx: multiprocessing.context.BaseContext, case: Case, root: Path, memory: int) -> Outcome:
    here, argv = _prepare(case, root)
    start = time.monotonic()
    proc = ctx.Process(target=_child, args=(argv, case.hook, here, memory))  # type: ignore[attr-defined]
    proc.start()
    proc.join(TIME_BOUND)
    status: int | None
    if proc.is_alive():
        proc.kill()
        proc.join()
        status = None
    else:
        status = proc.exitcode
        own = Path(here, ".status")
        if own.exists():
            status = int(own.read_text(encoding="ascii"))
    seconds = time.monotonic() - start
    def read(name: str) -> str:
        try:
            return Path(here, name).read_text(encoding="utf-8", errors="replace")
        except OSError:
            return ""
    peak = read(".peak")
    outcome = Outcome(case, status, read(".stdout"), read(".stderr"), seconds,
                      int(peak) if peak.isdigit() else 0)
    # FIFOs and read-only leftovers must not stop the clean-up.
    for dirpath, dirnames, _ in os.walk(here):
        for d in dirnames:
            p = os.path.join(dirpath, d)
            os.chmod(p, os.stat(p).st_mode | stat.S_IWUSR | stat.S_IXUSR)
    shutil.rmtree(here, ignore_errors=True)
    return outcome


def run(cases: Iterable[Case], jobs: int = 2) -> Iterator[Outcome]:
    """Run ``cases`` (``jobs`` at a time), yielding outcomes in the cases' order."""
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(PRELOAD)
    memory = MEMORY_BOUND
    with tempfile.TemporaryDirectory(prefix="ggc-hostile-") as d, ThreadPoolExecutor(jobs) as pool:
        root = Path(d)
        yield from pool.map(lambda c: run_one(ctx, c, root, memory), cases)


