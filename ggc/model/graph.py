"""Graph analyses of an explored state space, on its compressed sparse rows (scipy.sparse.csgraph).

A graph is a ``scipy.sparse.csr_matrix`` whose stored entries are its edges (row → column);
:func:`state_graph` makes one from an exploration's ``offsets`` and ``succ`` without copying
them. numpy and scipy are imported on first use: every ggc command imports the verifier, and
exploring needs only the standard library.
"""

from __future__ import annotations

from array import array
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

    Bools = npt.NDArray[np.bool_]

__all__ = ["state_graph", "can_reach", "bottom_sccs"]


def state_graph(offsets: array[int], succ: array[int]) -> Any:
    """The graph whose node i has the edges ``i → succ[offsets[i]:offsets[i + 1]]``."""
    import numpy as np
    import scipy.sparse as sp  # type: ignore[import-untyped]

    n = len(offsets) - 1
    indptr = np.frombuffer(offsets, dtype=np.int64)
    indices = np.frombuffer(succ, dtype=np.int32)
    return sp.csr_matrix((np.ones(len(indices), dtype=np.int8), indices, indptr), shape=(n, n))


def can_reach(graph: Any, targets: Sequence[int]) -> Bools:
    """Which nodes have a path (possibly empty) to one of ``targets``: a breadth-first search
    of the reversed graph from a node added in front of every target."""
    import numpy as np
    import scipy.sparse as sp
    from scipy.sparse.csgraph import breadth_first_order  # type: ignore[import-untyped]

    n = graph.shape[0]
    reverse = graph.T.tocsr()
    start = np.asarray(targets, dtype=reverse.indices.dtype)
    indptr = np.concatenate([reverse.indptr, [reverse.indptr[-1] + len(start)]])
    indices = np.concatenate([reverse.indices, start])
    fronted = sp.csr_matrix((np.ones(len(indices), dtype=np.int8), indices, indptr), shape=(n + 1, n + 1))
    order = breadth_first_order(fronted, n, directed=True, return_predecessors=False)
    mark = np.zeros(n + 1, dtype=bool)
    mark[order] = True
    return mark[:n]


def bottom_sccs(graph: Any, within: Bools) -> list[list[int]]:
    """The bottom strongly connected components of the sub-graph of nodes flagged ``within``,
    which must be closed under successors (so each component lies wholly inside or outside
    it): each component's nodes ascending, the components by their first node."""
    import numpy as np
    from scipy.sparse.csgraph import connected_components

    n = graph.shape[0]
    count, comp = connected_components(graph, directed=True, connection="strong")
    rows = np.repeat(np.arange(n), np.diff(graph.indptr))
    leaving = comp[rows] != comp[graph.indices]
    bottom = np.ones(count, dtype=bool)
    bottom[comp[rows[leaving]]] = False
    inside = np.zeros(count, dtype=bool)
    inside[comp[within]] = True
    keep = np.flatnonzero((bottom & inside)[comp])
    members = keep[np.argsort(comp[keep], kind="stable")]
    cuts = np.flatnonzero(np.diff(comp[members])) + 1
    groups = [g.tolist() for g in np.split(members, cuts)] if len(members) else []
    groups.sort(key=lambda g: g[0])
    return groups
