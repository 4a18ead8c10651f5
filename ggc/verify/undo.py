"""Which rule application undoes which: the semantic check of the single irreversible rule
(docs/semantics.md §3), shared by the explicit verifier and the proof for every N.

An application is *undone* when one application of some rule on the same modules restores the
configuration exactly: a destroy by a construct of the same two labels (on the same ports), a
construct by a destroy of the edge it made, a communicate that changes both labels by the
communicate of the same pair, a communicate that changes one label by any edge rule at that
module that changes it back. :func:`undone_by` decides it from what the application looked
like (:class:`~ggc.model.types.Application`), so the explorer's explicit types and the proof's shared ones give
the same answer.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from ggc.model.types import Application, ComponentTypes, ConstructRule, EdgeRule

__all__ = ["undone_by", "undo_sites", "undo_failures", "irreversibility_problem"]


def undone_by(app: Application, edge_rules: Mapping[tuple[int, int], Sequence[EdgeRule]],
              construct_rules: Mapping[tuple[int, int], Sequence[ConstructRule]]) -> int | None:
    """The rule of one application on the same modules that restores what ``app`` changed
    (None: none does). The rule indexes are :class:`~ggc.model.types.ComponentTypes`'."""
    (lu, lv), (nu, nv), ports = app.before, app.after, app.ports
    if app.connected == (True, False):  # a destroy: a construct on the same ports
        for rid, a, b, pa, pb in construct_rules.get((nu, nv), ()):
            if (a, b) == (lu, lv) and (pa, pb) == ports:
                return rid
        return None
    if app.connected == (False, True):  # a construct: the destroy of the edge it made
        for rid, a, b, keep, pa, pb in edge_rules.get((nu, nv), ()):
            if not keep and (a, b) == (lu, lv) and (pa, pb) == ports:
                return rid
        return None
    side = app.one_label
    if side is None:  # both labels change: the same pair must change back
        for rid, a, b, keep, pa, pb in edge_rules.get((nu, nv), ()):
            if keep and (a, b) == (lu, lv) and (pa, pb) == ports:
                return rid
        return None
    # One label changes: any edge at that module may change it back.
    if side == 0:
        old, new, edges = lu, nu, ((nv, ports[0], ports[1]),) + app.context
    else:
        old, new, edges = lv, nv, ((nu, ports[1], ports[0]),) + app.context
    for lw, pm, pw in edges:
        for rid, a, b, keep, pa, pb in edge_rules.get((new, lw), ()):
            if keep and (a, b) == (old, lw) and (pa, pb) == (pm, pw):
                return rid
    return None


def undo_sites(types: ComponentTypes, consumed: tuple[int, ...]) -> list[tuple[int, int | None]]:
    """Every rule application on these consumed types (one type: its edges; two: a construct
    between them) with the rule of the one application on the same modules that restores the
    configuration exactly (None: nothing does). No-op applications are left out."""
    return [(app.rule, undone_by(app, types.edge_rules, types.construct_rules))
            for app in types.applications(consumed)]


def undo_failures(types: ComponentTypes,
                  consumed_sets: Iterable[tuple[int, ...]]) -> list[tuple[tuple[int, ...], int, str]]:
    """Rule applications on these consumed types that break the single irreversible rule:
    a non-final rule that no one application on the same modules undoes, or an undone final rule."""
    out: list[tuple[tuple[int, ...], int, str]] = []
    for c in consumed_sets:
        for rid, undo in undo_sites(types, c):
            why = irreversibility_problem(rid, undo, types.final_rule)
            if why is not None:
                out.append((c, rid, why))
    return out


def irreversibility_problem(rule: int, undo: int | None, final_rule: int | None) -> str | None:
    """Why an application of ``rule`` (undone by ``undo``) breaks the single irreversible rule
    (None: it does not)."""
    if rule == final_rule:
        return f"the irreversible rule r{rule} is undone by rule r{undo}" if undo is not None else None
    if undo is None:
        return f"an application of rule r{rule} is not undone by any one rule application"
    return None
