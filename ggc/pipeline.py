"""The front door: a .gg file (or a rules.json) in, a checked RuleSet out.

:func:`load` is the one loader every command uses: a .gg target is parsed, lowered and compiled
with RSGP, a .gg grammar block (hand-written rules) is compiled as written, a rules.json is read
as it is; ``target`` picks a target or grammar block, ``frr`` and ``start`` override the file's
settings, and a :class:`LayoutSettings` also lays the target out on the grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ggc.compile.handwritten import compile_grammar
from ggc.compile.rsgp import compile_tree, target_of
from ggc.diagnostics import Diagnostic, GgcError, SourceFile
from ggc.dsl import ast
from ggc.dsl.lower import TargetTree, lower, select_rule_set, select_target, start_error
from ggc.dsl.lower import rule_set_names as file_rule_set_names
from ggc.dsl.parser import parse_text
from ggc.errorcodes import USAGE
from ggc.inputs import read_source
from ggc.rules.ir import RuleSet, Target

if TYPE_CHECKING:
    from ggc.layout.model import Layout, LayoutProblem
    from ggc.progress import Progress

__all__ = ["Compiled", "Loaded", "LayoutSettings", "compile_source", "compile_text", "is_rules_file",
           "load", "load_ruleset", "read_input", "rule_set_names", "layout_problem", "lay_out"]


@dataclass(frozen=True, slots=True)
class Compiled:
    """A compiled .gg target: its text, the lowered tree and the RSGP rule set."""

    source: SourceFile
    tree: TargetTree
    ruleset: RuleSet


@dataclass(frozen=True, slots=True)
class LayoutSettings:
    """How to lay a target out on the grid (see :func:`ggc.layout.solver.solve`)."""

    #: Seconds for finding a first layout (None: no limit).
    timeout: float | None
    #: Seconds for shrinking the bounding box afterwards (0: keep the first layout).
    optimise_time: float
    #: Let modules turn by quarter turns (port names are then the module's own).
    rotate: bool = False
    #: (module, direction its N port faces) pairs; only with ``rotate``.
    orient: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True, slots=True)
class Loaded:
    """What :func:`load` read: the file's text, the rule set (its target keeps the spans of a
    .gg source), and the grid layout when one was asked for."""

    source: SourceFile
    ruleset: RuleSet
    layout: Layout | None = None


def compile_text(text: str, path: str = "<string>", target: str | None = None,
                 frr: float | int | None = None, start: str | None = None) -> Compiled:
    """Parse, check and compile .gg source text (``GgcError`` on any user mistake).

    ``frr`` and ``start`` override the target's settings, as the command line does; a ``start``
    that is not a leaf of the target is a usage error (exit code 2).
    """
    source = SourceFile(path, text)
    return _compile(source, _lowered(source, target), frr, start)


def compile_source(path: str, target: str | None = None, frr: float | int | None = None,
                   start: str | None = None) -> Compiled:
    """Read and compile a .gg file."""
    source = read_source(path)
    return compile_text(source.text, path, target, frr, start)


def is_rules_file(path: str) -> bool:
    """Whether a path names a rules.json (by its ending) rather than a .gg source."""
    return path.endswith(".json")


def read_input(source: SourceFile, target: str | None = None) -> Target | RuleSet:
    """The target ``target`` of a .gg file (lowered, with its spans, not compiled), or a
    rules.json read as it is (``target`` does not apply to it)."""
    if is_rules_file(source.path):
        from ggc.rules.serial import from_json

        return from_json(source.text, source.path)
    file = parse_text(source.text, source.path)
    chosen = select_rule_set(file, target)
    if isinstance(chosen, ast.Grammar):
        return compile_grammar(file, chosen).target
    return target_of(lower(file, chosen))


def rule_set_names(source: SourceFile) -> list[str | None]:
    """The names of the rule sets a file holds, in its order, for ``--all-targets``: every
    grammar block of a .gg file and every target no grammar block builds; ``[None]`` for a
    rules.json (its one rule set). GgcError (located) for a .gg that does not parse."""
    if is_rules_file(source.path):
        return [None]
    return list(file_rule_set_names(parse_text(source.text, source.path)))


def load(source: SourceFile, target: str | None = None, frr: float | int | None = None,
         start: str | None = None, layout: LayoutSettings | None = None,
         progress: Progress | None = None) -> Loaded:
    """The rule set of a .gg file (compiled) or of a ggc-rules/1 file (read as it is).

    ``target`` picks the target of a .gg file and ``start`` its start leaf; ``frr`` weighs the
    forward rules (for a rules.json as the compiler would: forward rules ``frr``, reversals 1).
    With ``layout`` the target is also laid out on the grid (:func:`lay_out`); the rule set is
    returned as read, the layout beside it; ``progress`` follows the layout search
    (:func:`lay_out`).
    """
    if is_rules_file(source.path):
        from ggc.rules.serial import from_json

        read = from_json(source.text, source.path)
        rs = read.reweighed(frr) if frr is not None else read
    else:
        file = parse_text(source.text, source.path)
        chosen = select_rule_set(file, target)
        if isinstance(chosen, ast.Grammar):
            if start is not None:
                raise GgcError(Diagnostic(f"--start {start}: picks where RSGP starts growing a target; "
                                          f"grammar '{chosen.name.text}' is written by hand", USAGE))
            written = compile_grammar(file, chosen)
            rs = written.reweighed(frr) if frr is not None else written
        else:
            rs = _compile(source, lower(file, chosen), frr, start).ruleset
    if layout is None:
        return Loaded(source, rs)
    return Loaded(source, rs, lay_out(layout_problem(source.path, rs, layout), layout, progress))


def load_ruleset(path: str, target: str | None = None, frr: float | int | None = None,
                 start: str | None = None) -> RuleSet:
    """The rule set of a .gg file or a rules.json on disk (see :func:`load`)."""
    return load(read_source(path), target, frr, start).ruleset


def layout_problem(path: str, read: Target | RuleSet, settings: LayoutSettings) -> LayoutProblem:
    """The grid-layout problem of the target of what :func:`read_input` or :func:`load` read from
    ``path``: its port annotations, located when it comes from a .gg."""
    from ggc.layout.model import problem_from_target

    target = read.target if isinstance(read, RuleSet) else read
    return problem_from_target(target, settings.rotate, dict(settings.orient), path)


def lay_out(problem: LayoutProblem, settings: LayoutSettings, progress: Progress | None = None) -> Layout:
    """Solve ``problem`` within the settings' limits, and check the answer independently: a
    layout that fails the validator is a bug in ggc (``RuntimeError``), never returned.
    ``progress`` follows the tightening of the box (:func:`ggc.layout.solver.solve`)."""
    from ggc.layout.solver import solve
    from ggc.layout.validate import validate

    layout = solve(problem, timeout=settings.timeout, optimise_time=settings.optimise_time, progress=progress)
    errors = validate(problem, layout)
    if errors:
        raise RuntimeError("the layout solver produced an invalid layout: " + "; ".join(errors[:5]))
    return layout


def _lowered(source: SourceFile, target: str | None) -> TargetTree:
    file = parse_text(source.text, source.path)
    return lower(file, select_target(file, target))


def _compile(source: SourceFile, tree: TargetTree, frr: float | int | None, start: str | None) -> Compiled:
    if start is not None:
        why = start_error(tree, start)
        if why is not None:
            raise GgcError(Diagnostic(f"--start {start}: {why}", USAGE))
    return Compiled(source, tree, compile_tree(tree, frr=frr, start=start))
