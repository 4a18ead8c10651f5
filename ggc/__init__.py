"""ggc — a graph-grammar compiler and verification toolkit for self-assembling modular robots.

The stages are functions from one immutable value to the next::

    .gg text --parse--> ast.File --lower--> TargetTree --compile_tree (RSGP)--> RuleSet --> rules.json

This package offers the entry points a study starts with (docs/api.md walks through them):
compiling a target (:func:`compile_source`, :func:`compile_text`, :func:`compile_graph` from a
networkx graph) or reading a rule set (:func:`load_ruleset`); verifying it (:class:`ComponentTypes`,
:func:`verify_run`, :func:`prove_all_n`); simulating it (:class:`RunSpec`, :func:`run_trials`,
:func:`summarize`); analysing it exactly (:func:`build_chain`, :func:`analyse`); the rule IR and
the error types. Every subpackage lists what it offers in its ``__all__``.

The names of the later stages load on first use: ``import ggc`` (and so every ``ggc`` command)
does not pay for numpy, scipy, z3 or networkx until they are needed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ggc._lazy import lazy_getattr
from ggc.diagnostics import Diagnostic, GgcError, Span
from ggc.pipeline import Compiled, compile_source, compile_text, load_ruleset
from ggc.rules.ir import FREE_LABEL, Provenance, Rule, RuleKind, RuleSet, Step, Target
from ggc.version import __version__

if TYPE_CHECKING:
    from ggc.analyze.solve import analyse
    from ggc.model.chain import build_chain
    from ggc.model.types import ComponentTypes
    from ggc.nx import compile_graph, target_graph
    from ggc.sim.asa import ASAParams
    from ggc.sim.engine import get_engine
    from ggc.sim.metrics import summarize
    from ggc.sim.params import SimParams
    from ggc.sim.results import RunSpec, run_trials
    from ggc.verify.alln import prove_all_n
    from ggc.verify.properties import verify_run

_LAZY = {
    "compile_graph": "ggc.nx",
    "target_graph": "ggc.nx",
    "ComponentTypes": "ggc.model.types",
    "verify_run": "ggc.verify.properties",
    "prove_all_n": "ggc.verify.alln",
    "get_engine": "ggc.sim.engine",
    "SimParams": "ggc.sim.params",
    "ASAParams": "ggc.sim.asa",
    "RunSpec": "ggc.sim.results",
    "run_trials": "ggc.sim.results",
    "summarize": "ggc.sim.metrics",
    "build_chain": "ggc.model.chain",
    "analyse": "ggc.analyze.solve",
}

__all__ = [
    "__version__",
    # errors
    "Diagnostic",
    "GgcError",
    "Span",
    # the rule IR
    "FREE_LABEL",
    "Provenance",
    "Rule",
    "RuleKind",
    "RuleSet",
    "Step",
    "Target",
    # compile
    "Compiled",
    "compile_source",
    "compile_text",
    "load_ruleset",
    # the later stages, loaded on first use (_LAZY)
    "compile_graph",
    "target_graph",
    "ComponentTypes",
    "verify_run",
    "prove_all_n",
    "get_engine",
    "SimParams",
    "ASAParams",
    "RunSpec",
    "run_trials",
    "summarize",
    "build_chain",
    "analyse",
]

__getattr__ = lazy_getattr("ggc", _LAZY)
