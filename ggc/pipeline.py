"""The front door: .gg file (or rules.json) in, checked RuleSet out."""

from __future__ import annotations

from dataclasses import dataclass

from ggc.compile.rsgp import compile_tree
from ggc.diagnostics import Diagnostic, GgcError, SourceFile
from ggc.dsl.lower import TargetTree, lower, select_target, start_error
from ggc.dsl.parser import parse_text, read_source
from ggc.rules.ir import RuleSet

__all__ = ["Compiled", "compile_source", "compile_text", "load_ruleset", "load_text", "is_rules_file"]


@dataclass(frozen=True, slots=True)
class Compiled:
    source: SourceFile
    tree: TargetTree
    ruleset: RuleSet


def compile_text(text: str, path: str = "<string>", target: str | None = None,
                 frr: float | int | None = None, start: str | None = None) -> Compiled:
    """Parse, check and compile .gg source text (``GgcError`` on any user mistake).

    ``frr`` and ``start`` override the target's settings, as the command line does; a ``start``
    that is not a leaf of the target is a usage error (exit code 2).
    """
    source = SourceFile(path, text)
    file = parse_text(text, path)
    tree = lower(file, select_target(file, target))
    if start is not None:
        why = start_error(tree, start)
        if why is not None:
            raise GgcError(Diagnostic(f"--start {start}: {why}", "usage"), exit_code=2)
    return Compiled(source, tree, compile_tree(tree, frr=frr, start=start))


def compile_source(path: str, target: str | None = None, frr: float | int | None = None,
                   start: str | None = None) -> Compiled:
    """Read and compile a .gg file."""
    source = read_source(path)
    return compile_text(source.text, path, target, frr, start)


def is_rules_file(path: str) -> bool:
    """Whether a path names a rules.json (by its ending) rather than a .gg source."""
    return path.endswith(".json")


def load_text(text: str, path: str, target: str | None = None, frr: float | int | None = None,
              start: str | None = None) -> RuleSet:
    """A rule set from the text of a .gg file (compiled) or of a ggc-rules/1 file (read as it
    is; ``frr`` re-weighs it as the compiler would: forward rules ``frr``, reversals 1)."""
    if is_rules_file(path):
        from ggc.rules.serial import from_json

        rs = from_json(text, path)
        return rs.reweighed(frr) if frr is not None else rs
    return compile_text(text, path, target, frr, start).ruleset


def load_ruleset(path: str, target: str | None = None, frr: float | int | None = None,
                 start: str | None = None) -> RuleSet:
    """A rule set from a .gg file or a rules.json (see :func:`load_text`)."""
    return load_text(read_source(path).text, path, target, frr, start)
