"""ggc — a graph-grammar compiler and verification toolkit for self-assembling modular robots.

The stages are functions from one immutable value to the next::

    .gg text --parse--> ast.File --lower--> TargetTree --compile_tree (RSGP)--> RuleSet --> rules.json
"""

from ggc.diagnostics import Diagnostic, GgcError, Span  # noqa: E402
from ggc.pipeline import compile_source, compile_text, load_ruleset  # noqa: E402
from ggc.rules.ir import FREE_LABEL, Provenance, Rule, RuleKind, RuleSet, Step, Target  # noqa: E402
from ggc.version import __version__  # noqa: E402

__all__ = [
    "__version__",
    "Diagnostic",
    "GgcError",
    "Span",
    "FREE_LABEL",
    "Provenance",
    "Rule",
    "RuleKind",
    "RuleSet",
    "Step",
    "Target",
    "compile_source",
    "compile_text",
    "load_ruleset",
]
