"""Exact analysis of a rule set's reachable Markov chain: expected assembly time, its standard
deviation, the completion-time distribution, rule applications by kind, and the optimal FRR."""

from ggc.analyze.chain import Chain, ChainTooLarge, build_chain
from ggc.analyze.solve import Analysis, analyse, completion_curve

__all__ = ["Chain", "ChainTooLarge", "build_chain", "Analysis", "analyse", "completion_curve"]
