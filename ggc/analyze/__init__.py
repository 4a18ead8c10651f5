"""Exact analysis of a rule set's reachable Markov chain: expected assembly time, its standard
deviation, the completion-time distribution, rule applications by kind, and the optimal FRR.

The names below load on first use (scipy is slow to import, and every ggc command builds the
parser of ``ggc analyze``).
"""

from __future__ import annotations

from ggc._lazy import lazy_getattr

_EXPORTS = {
    "Chain": "ggc.model.chain",
    "ChainTooLarge": "ggc.model.chain",
    "build_chain": "ggc.model.chain",
    "Analysis": "ggc.analyze.solve",
    "analyse": "ggc.analyze.solve",
    "completion_curve": "ggc.analyze.solve",
}

__all__ = list(_EXPORTS)


__getattr__ = lazy_getattr("ggc.analyze", _EXPORTS)
