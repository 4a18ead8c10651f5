"""Verifying as ``ggc verify`` does, for the command line (:mod:`ggc.commands.verify`), the
pre-commit hook (:mod:`ggc.commands.hook`) and Python callers: :func:`verify_input` loads a .gg or
rules.json and verifies it; :func:`run` verifies a rule set, every property for a range of
module counts or for every N, as one :class:`~ggc.verify.report.Report`; :func:`check_verifiable` says which
rule sets the explorer can take.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from ggc.diagnostics import Diagnostic, GgcError, SourceFile, UsageError
from ggc.errorcodes import LABELS, RULE_IDS, WEIGHT
from ggc.pipeline import load
from ggc.progress import Progress, ProgressFactory
from ggc.rules.check import check
from ggc.rules.ir import RuleSet
from ggc.verify.report import Report

__all__ = ["verify_input", "run", "check_verifiable", "parse_modules", "DEFAULT_MAX_STATES"]

DEFAULT_MAX_STATES = 5_000_000


def parse_modules(text: str) -> tuple[int, int]:
    """``N`` or ``A..B`` (inclusive) as a range of module counts (an argparse ``type=``)."""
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


def check_verifiable(rs: RuleSet, path: str) -> None:
    """GgcError (one diagnostic per broken invariant, naming ``path``) unless the explorer can
    take ``rs``: the target is a tree whose records line up, and the rules' ids, weights and
    labels are well formed. The invariants the properties judge (reversals, the irreversible
    rule) are left to them."""
    bad = [v for v in check(rs) if v.code.startswith("target-") or v.code in (RULE_IDS, WEIGHT, LABELS)]
    if bad:
        raise GgcError([Diagnostic(f"{v.message}", v.code, path=path) for v in bad])


def _states(line: Progress) -> Callable[[int, int, float], None]:
    """The explorer's callback (expanded, discovered, seconds) as a stage's progress."""
    def report(expanded: int, discovered: int, _seconds: float) -> None:
        line(expanded, discovered)
    return report


def run(rs: RuleSet, modules: tuple[int, int] | None = None, max_states: int | None = DEFAULT_MAX_STATES,
        strict: bool = False, all_n: bool = False, input_name: str = "<rules>",
        progress: ProgressFactory | None = None) -> Report:
    """Verify a rule set; a :class:`~ggc.verify.report.Report`.

    Without ``modules``: prove every property for every N from the fewest modules that form a
    complete target (:func:`ggc.verify.alln.prove_all_n`); where the proof does not go through,
    also explore explicitly at the rule set's ``modules`` setting, else the target's size. With
    ``modules``: explore each N of that range, and with ``all_n`` also prove for every N
    (the verdict then counts the proof's failures only). ``progress`` gives each explicit run
    a stage ``N = n`` whose callback gets (states expanded, states discovered) as the
    exploration goes (:mod:`ggc.progress`)."""
    from ggc.verify.alln import COUNTEREXAMPLE_STATES, prove_all_n
    from ggc.verify.geometry import verifier_types
    from ggc.verify.properties import verify_run

    if modules is not None:
        from ggc.model.chain import least_states

        for n in modules:
            least = least_states(rs, n)
            if max_states is not None and least > max_states:
                # Known without exploring: refused at once, not after minutes of exploration.
                raise UsageError(f"N = {n:,}: at least {least:,} reachable states, more than "
                                 f"--max-states {max_states:,}; raise --max-states or verify fewer --modules")
    model = verifier_types(rs)
    every_n = modules is None
    search = COUNTEREXAMPLE_STATES if max_states is None else min(max_states, COUNTEREXAMPLE_STATES)
    proof = prove_all_n(model, search_states=search, strict=strict) if every_n or all_n else None
    if every_n:
        default = rs.modules if rs.modules is not None else rs.target.size
        lo, hi = (default, default) if proof is None or not proof.proved else (1, 0)
    else:
        assert modules is not None
        lo, hi = modules
    runs = []
    for n in range(lo, hi + 1):
        runs.append(verify_run(model, n, max_states, strict,
                               None if progress is None else _states(progress(f"N = {n}"))))
    return Report(input_name, rs, model, runs, proof, strict, max_states, every_n)


def verify_input(source: SourceFile, target: str | None = None, frr: float | int | None = None,
                 start: str | None = None, forward_only: bool = False,
                 modules: tuple[int, int] | None = None, max_states: int | None = DEFAULT_MAX_STATES,
                 strict: bool = False, all_n: bool = False,
                 progress: ProgressFactory | None = None) -> Report:
    """Load ``source`` (:func:`ggc.pipeline.load` with ``target``, ``frr``, ``start``), check
    that it can be verified, drop the reversals with ``forward_only``, and :func:`run` it; the
    report names the file. GgcError for a mistake in the input."""
    rs = load(source, target, frr, start).ruleset
    check_verifiable(rs, source.path)
    if forward_only:
        rs = rs.without_reversals()
    return run(rs, modules, max_states, strict, all_n, source.path, progress)
