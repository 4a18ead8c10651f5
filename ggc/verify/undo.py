"""Which rule application undoes which: the semantic check of the single irreversible rule
(docs/semantics.md §3), shared by the explicit verifier and ``--all-n``.

An application is *undone* when one application of some rule on the same modules restores the
configuration exactly: a destroy by a construct of the same two labels, a communicate that
changes both labels by the communicate of the same pair, a communicate that changes one label
by any edge rule at that module that changes it back.
"""

from __future__ import annotations

from collections.abc import Iterable

from ggc.model.types import ComponentTypes

__all__ = ["undo_sites", "undo_failures"]


def _undo_edge(types: ComponentTypes, labels: tuple[int, ...], adj: tuple[tuple[int, ...], ...], u: int,
               v: int, nu: int, nv: int, keep: bool) -> int | None:
    lu, lv = labels[u], labels[v]
    if not keep:  # a destroy is undone only by a construct on the same two modules
        for rid, a, b in types.construct_rules.get((nu, nv), ()):
            if (a, b) == (lu, lv):
                return rid
        return None
    if nu != lu and nv != lv:  # both labels must come back: the same pair
        for rid, a, b, k in types.edge_rules.get((nu, nv), ()):
            if k and (a, b) == (lu, lv):
                return rid
        return None
    # One label changed: any edge at that module may change it back.
    x, old, new = (u, lu, nu) if nu != lu else (v, lv, nv)
    for w in adj[x]:
        lw = (nv if w == v else nu if w == u else labels[w])
        for rid, a, b, k in types.edge_rules.get((new, lw), ()):
            if k and (a, b) == (old, lw):
                return rid
    return None


def undo_sites(types: ComponentTypes, consumed: tuple[int, ...]) -> list[tuple[int, int | None]]:
    """Every rule application on these consumed types (one type: its edges; two: a construct
    between them) with the rule of the one application on the same modules that restores the
    configuration exactly (None: nothing does). No-op applications are left out."""
    out: list[tuple[int, int | None]] = []
    if len(consumed) == 1:
        t = consumed[0]
        labels, adj = types.labels[t], types.adj[t]
        for u in range(len(labels)):
            for v in adj[u]:
                if v < u:
                    continue
                for rid, nu, nv, keep in types.edge_rules.get((labels[u], labels[v]), ()):
                    if keep and (nu, nv) == (labels[u], labels[v]):
                        continue
                    out.append((rid, _undo_edge(types, labels, adj, u, v, nu, nv, keep)))
        return out
    a, b = consumed
    la, lb = types.labels[a], types.labels[b]
    for x in range(len(la)):
        for y in range(len(lb)):
            for rid, na, nb in types.construct_rules.get((la[x], lb[y]), ()):
                undo = None
                for q, p, r, k in types.edge_rules.get((na, nb), ()):
                    if not k and (p, r) == (la[x], lb[y]):
                        undo = q
                        break
                out.append((rid, undo))
    return out


def undo_failures(types: ComponentTypes,
                  consumed_sets: Iterable[tuple[int, ...]]) -> list[tuple[tuple[int, ...], int, str]]:
    """Rule applications on these consumed types that break the single irreversible rule:
    a non-final rule that no one application on the same modules undoes, or an undone final rule."""
    out: list[tuple[tuple[int, ...], int, str]] = []
    for c in consumed_sets:
        for rid, undo in undo_sites(types, c):
            if rid == types.final_rule:
                if undo is not None:
                    out.append((c, rid, f"the irreversible rule r{rid} is undone by rule r{undo}"))
            elif undo is None:
                out.append((c, rid, f"an application of rule r{rid} is not undone by any one rule application"))
    return out
