"""The reachable Markov chain the analyser solves: :mod:`ggc.model.chain`, named here for the
analyse command."""

from __future__ import annotations

from ggc.model.chain import KIND_NAMES, SEMANTICS, Chain, ChainTooLarge, Semantics, build_chain

__all__ = ["Chain", "Semantics", "SEMANTICS", "build_chain", "ChainTooLarge", "KIND_NAMES"]
