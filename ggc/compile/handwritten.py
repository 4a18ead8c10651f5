"""Hand-written grammars: a ``grammar NAME builds TARGET { … }`` block of a .gg file compiled to
the same rule IR as RSGP's output (docs/language.md, "Hand-written grammars").

Rules get ids 1, 2, … in the order they are written (a ``<=>`` rule is followed by its reversal);
every mistake is a located diagnostic, all of them reported together. What the rules then do —
whether they deadlock, build something else, or have one irreversible rule — is for
``ggc verify`` to judge, not a reason to refuse the block.
"""

from __future__ import annotations

import math

from ggc.compile.rsgp import target_of
from ggc.diagnostics import Diagnostic, GgcError, Span
from ggc.dsl import ast
from ggc.dsl.lower import lower
from ggc.errorcodes import (
    BAD_REVERSAL,
    BAD_SETTING,
    DUPLICATE_RULE,
    DUPLICATE_SETTING,
    EMPTY_GRAMMAR,
    GRAMMAR_TARGET,
    RULE_KIND,
    RULE_OPTION,
    RULE_PORT,
    UNKNOWN_LABEL,
    UNKNOWN_RULE,
    UNKNOWN_SETTING,
)
from ggc.ports import PORTS
from ggc.rules.check import is_exact_reversal
from ggc.rules.ir import FREE_LABEL, Provenance, Rule, RuleKind, RuleSet, Step

__all__ = ["compile_grammar"]

_SETTINGS = ("modules", "free")
_INVERSE = {RuleKind.CONSTRUCT: RuleKind.DESTROY, RuleKind.DESTROY: RuleKind.CONSTRUCT,
            RuleKind.COMMUNICATE: RuleKind.COMMUNICATE}


def _show(side: ast.Side) -> str:
    return f"{side.left.label.text} {'- ' if side.connected else ''}{side.right.label.text}"


class _Compiler:
    """Collects the rules of one grammar block and every mistake in them."""

    def __init__(self, grammar: ast.Grammar) -> None:
        self.grammar = grammar
        self.diags: list[Diagnostic] = []

    def error(self, message: str, code: str, span: Span, hint: str | None = None,
              notes: tuple[tuple[str, Span | None], ...] = ()) -> None:
        self.diags.append(Diagnostic(message, code, span=span, hint=hint, notes=notes))

    def settings(self, size: int) -> tuple[int | None, str]:
        seen: dict[str, ast.Setting] = {}
        modules: int | None = None
        free = FREE_LABEL
        for st in self.grammar.body:
            if not isinstance(st, ast.Setting):
                continue
            key = st.key.text
            if key not in _SETTINGS:
                self.error(f"unknown setting '{key}' in a grammar block", UNKNOWN_SETTING, st.key.span,
                           hint="a grammar block's settings are modules and free")
                continue
            if key in seen:
                self.error(f"setting '{key}' is given twice", DUPLICATE_SETTING, st.key.span,
                           notes=(("the first value is here", seen[key].span),))
                continue
            seen[key] = st
            v = st.value
            if key == "modules":
                if not isinstance(v, int) or v < size:
                    self.error(f"modules must be a whole number of at least the target's {size} modules",
                               BAD_SETTING, st.value_span)
                else:
                    modules = v
            elif not isinstance(v, ast.Name):
                self.error("free must be a label (the label of a free module)", BAD_SETTING, st.value_span)
            else:
                free = v.text
        return modules, free

    def ports(self, decl: ast.RuleDecl) -> tuple[str | None, str | None]:
        """The two modules' docking ports on the edge the rule makes, breaks or talks over."""
        found: list[tuple[str | None, Span | None]] = [(None, None), (None, None)]
        for side in (decl.lhs, decl.rhs):
            for i, end in enumerate((side.left, side.right)):
                if end.port is None:
                    continue
                port = end.port.name.text
                if not side.connected:
                    self.error(f"port {end.label.text}.{port} is on an unconnected side: a port names "
                               "where a module docks its neighbour", RULE_PORT, end.port.span,
                               hint="write ports on the side with '-'")
                elif port not in PORTS:
                    self.error(f"unknown port '{port}'", RULE_PORT, end.port.span,
                               hint="the docking ports are " + " ".join(PORTS))
                elif found[i][0] is not None and found[i][0] != port:
                    self.error(f"the two sides give module {i + 1} of the rule the ports {found[i][0]} and "
                               f"{port}; a communication keeps its edge", RULE_PORT, end.port.span,
                               notes=(("the other port is here", found[i][1]),))
                else:
                    found[i] = (port, end.port.span)
        return found[0][0], found[1][0]

    def options(self, decl: ast.RuleDecl) -> tuple[float | int, bool, ast.Name | None]:
        weight: float | int = 1
        irreversible = False
        reverses: ast.Name | None = None
        seen: dict[str, Span] = {}
        for key, value, span in decl.options:
            if key in seen:
                self.error(f"option '{key}' is given twice", RULE_OPTION, span,
                           notes=(("the first one is here", seen[key]),))
                continue
            seen[key] = span
            if key == "weight":
                assert isinstance(value, (int, float))
                if not (value > 0 and math.isfinite(value)):
                    self.error("a weight is a positive number", RULE_OPTION, span,
                               hint="e.g. 'weight 2' (rules without one weigh 1)")
                else:
                    weight = value
            elif key == "irreversible":
                irreversible = True
            else:
                assert isinstance(value, ast.Name)
                reverses = value
        if irreversible and (decl.both_ways or reverses is not None):
            self.error("an irreversible rule has no reversal" if decl.both_ways
                       else "a reversal cannot be the irreversible rule", RULE_OPTION, seen["irreversible"],
                       hint="write '=>' for the irreversible rule" if decl.both_ways else None)
        if decl.both_ways and reverses is not None:
            self.error("'<=>' already writes this rule's reversal: it reverses no other rule", RULE_OPTION,
                       seen["reverses"], hint="write '=>' for a rule that reverses another")
        return weight, irreversible, reverses

    def rules(self, free: str) -> list[Rule]:
        out: list[Rule] = []
        named: dict[str, tuple[int, ast.RuleDecl]] = {}
        pending: list[tuple[int, ast.RuleDecl, ast.Name]] = []
        made_by: dict[int, int] = {}  # reversal id -> rule it reverses
        for decl in self.grammar.body:
            if not isinstance(decl, ast.RuleDecl):
                continue
            rid = len(out) + 1
            if decl.name is not None:
                first = named.get(decl.name.text)
                if first is not None:
                    self.error(f"a rule named '{decl.name.text}' is already defined", DUPLICATE_RULE,
                               decl.name.span, notes=(("the first one is here", first[1].span),))
                else:
                    named[decl.name.text] = (rid, decl)
            kind = RuleKind.of(decl.lhs.connected, decl.rhs.connected)
            ports = self.ports(decl)
            weight, irreversible, reverses = self.options(decl)
            if kind is None:
                self.error(f"'{_show(decl.lhs)} => {_show(decl.rhs)}' connects nothing and disconnects "
                           "nothing: no rule kind", RULE_KIND, decl.span,
                           hint="write '-' between the labels of a connected side: 'a b => c - d' "
                                "connects, 'a - b => c d' disconnects, 'a - b => c - d' communicates")
                continue
            prov = Provenance(Step.HAND_WRITTEN, None, decl.span)
            lhs = (decl.lhs.left.label.text, decl.lhs.right.label.text)
            rhs = (decl.rhs.left.label.text, decl.rhs.right.label.text)
            out.append(Rule(rid, kind, lhs, rhs, weight, None, irreversible, ports, prov))
            if decl.both_ways:
                out.append(Rule(rid + 1, _INVERSE[kind], rhs, lhs, 1, rid, False, ports, prov))
                made_by[rid + 1] = rid
            if reverses is not None:
                pending.append((rid, decl, reverses))
        by_id = {r.id: r for r in out}
        reversals = {rid for rid, _d, _t in pending}
        reversed_by: dict[int, tuple[int, Span]] = {f: (rev, by_id[rev].provenance.span or self.grammar.span)
                                                    for rev, f in made_by.items()}
        for rid, decl, target in pending:
            entry = named.get(target.text)
            if entry is None:
                known = ", ".join(named) or "no rule is named"
                self.error(f"'reverses {target.text}': no rule is named '{target.text}'", UNKNOWN_RULE,
                           target.span, hint=f"named rules: {known}; name a rule with 'NAME: LHS => RHS'")
                continue
            fid, fdecl = entry
            f, r = by_id.get(fid), by_id.get(rid)
            if f is None or r is None:
                continue  # a rule without a kind, already reported
            if f.reverse_of is not None or fid in reversals:
                self.error(f"rule '{target.text}' is itself a reversal", BAD_REVERSAL, target.span)
                continue
            if not is_exact_reversal(f.kind, f.lhs, f.rhs, r.kind, r.lhs, r.rhs):
                self.error(f"this rule does not undo rule '{target.text}' ({_show(fdecl.lhs)} => "
                           f"{_show(fdecl.rhs)}) exactly: its reversal is '{_show(fdecl.rhs)} => "
                           f"{_show(fdecl.lhs)}'", BAD_REVERSAL, decl.span,
                           notes=(("the rule it names is here", fdecl.span),),
                           hint=f"write 'name: {_show(fdecl.lhs)} <=> {_show(fdecl.rhs)}' for a rule and its "
                                "exact reversal")
                continue
            if fid in reversed_by:
                self.error(f"rule '{target.text}' is already reversed", BAD_REVERSAL, target.span,
                           notes=(("its reversal is here", reversed_by[fid][1]),))
                continue
            reversed_by[fid] = (rid, decl.span)
            by_id[rid] = Rule(r.id, r.kind, r.lhs, r.rhs, r.weight, fid, r.irreversible, r.ports, r.provenance)
        out = [by_id[r.id] for r in out]
        self.labels(out, free)
        return out

    def labels(self, rules: list[Rule], free: str) -> None:
        """A label on a left-hand side that is neither free nor produced is a mistake (a typo,
        most often): the rule could never apply."""
        made = {free}
        for r in rules:
            made.update(r.rhs)
        for decl in self.grammar.body:
            if isinstance(decl, ast.RuleDecl):
                for end in (decl.lhs.left, decl.lhs.right):
                    if end.label.text not in made:
                        known = ", ".join(sorted(made))
                        self.error(f"label '{end.label.text}' is neither the free label '{free}' nor produced "
                                   "by any rule, so this rule could never apply", UNKNOWN_LABEL,
                                   end.label.span, hint=f"the labels rules produce: {known}")


def compile_grammar(file: ast.File, grammar: ast.Grammar) -> RuleSet:
    """The rule set of a grammar block: its rules, in the order written, and the checked target
    it builds. GgcError with every mistake, located (the target's own mistakes included)."""
    targets = {d.name.text: d for d in file.definitions if isinstance(d, ast.Target)}
    target = targets.get(grammar.builds.text)
    if target is None:
        known = ", ".join(targets) or "none"
        raise GgcError(Diagnostic(f"grammar '{grammar.name.text}' builds '{grammar.builds.text}', which is not "
                                  "a target of this file", GRAMMAR_TARGET, span=grammar.builds.span,
                                  hint=f"the file's targets: {known}"))
    tree = lower(file, target)
    c = _Compiler(grammar)
    modules, free = c.settings(len(tree.nodes))
    rules = c.rules(free)
    if not rules and not c.diags:
        c.error(f"grammar '{grammar.name.text}' has no rules", EMPTY_GRAMMAR, grammar.name.span,
                hint="write rules such as 'A A => a - b'")
    if c.diags:
        raise GgcError(sorted(c.diags, key=lambda d: (d.span.line, d.span.column) if d.span else (0, 0)))
    return RuleSet(target_of(tree), tuple(rules), free, 1, modules, None, (("grammar", grammar.name.text),))
