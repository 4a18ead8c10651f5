"""What one ``ggc verify`` invocation found (:class:`Report`), and the format and JSON
Schema of its ``ggc-verify/1`` JSON. The writers of every format are in :mod:`ggc.emit`
(``verify_text``, ``verify_json``, ``verify_junit``, ``verify_dot``).

Reports are deterministic: they hold no timings (``--timing`` adds them to the text report
only), and everything is listed in a fixed order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ggc.model.types import ComponentTypes
from ggc.rules.ir import RuleSet
from ggc.verify.alln import AllN
from ggc.verify.geometry import Checks, checks
from ggc.verify.properties import RunResult

__all__ = ["Report", "FORMAT", "JSON_SCHEMA"]

FORMAT = "ggc-verify/1"


@dataclass(slots=True)
class Report:
    """Everything one ``ggc verify`` invocation found."""

    input: str
    ruleset: RuleSet
    types: ComponentTypes
    runs: list[RunResult]
    all_n: AllN | None
    strict: bool
    max_states: int | None
    #: Whether the verdict is the one for every N (no ``--modules``): it passes only when the
    #: proof for every N holds, and is undecided when it neither holds nor fails.
    every_n: bool = False

    @property
    def checks(self) -> Checks:
        """Whether ports and geometry were checked (docs/verify.md, "Ports and geometry")."""
        return checks(self.types)

    @property
    def verdict(self) -> str:
        if any(r.failed for r in self.runs) or (self.all_n is not None and self.all_n.failed):
            return "fail"
        if self.every_n:
            return "pass" if self.all_n is not None and self.all_n.proved else "limit"
        if any(r.undecided for r in self.runs):
            return "limit"
        return "pass"

    @property
    def exit_code(self) -> int:
        return {"pass": 0, "fail": 1, "limit": 3}[self.verdict]


_STEP = {
    "type": "object",
    "required": ["rule", "kind", "before", "after", "connected_before", "connected_after"],
    "properties": {
        "rule": {"type": "integer"},
        "kind": {"enum": ["construct", "destroy", "communicate"]},
        "before": {"type": "array", "items": {"type": "string"}, "minItems": 2, "maxItems": 2},
        "after": {"type": "array", "items": {"type": "string"}, "minItems": 2, "maxItems": 2},
        "connected_before": {"type": "boolean"},
        "connected_after": {"type": "boolean"},
    },
}
_STATE = {
    "type": "object",
    "required": ["free", "components"],
    "properties": {
        "free": {"type": "integer", "minimum": 0},
        "components": {"type": "array", "items": {
            "type": "object",
            "required": ["count", "size", "complete", "subtree_of_target", "tree", "labels", "edges"],
            "properties": {
                "count": {"type": "integer", "minimum": 1},
                "size": {"type": "integer", "minimum": 1},
                "complete": {"type": "boolean"},
                "subtree_of_target": {"type": "boolean"},
                "tree": {"type": "string"},
                "labels": {"type": "array", "items": {"type": "string"}},
                "edges": {"type": "array", "items": {"type": "array", "items": {"type": "integer"},
                                                     "minItems": 2, "maxItems": 2}},
            }}},
    },
}
#: The JSON Schema of ``ggc verify --format json`` (documented in docs/verify.md).
JSON_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "ggc-verify/1",
    "type": "object",
    "required": ["format", "input", "target", "rules", "frr", "strict", "max_states", "checks", "runs", "all_n",
                 "every_n", "verdict", "exit_code"],
    "properties": {
        "format": {"const": FORMAT},
        "input": {"type": "string"},
        "target": {"type": "object", "required": ["name", "modules"],
                   "properties": {"name": {"type": "string"}, "modules": {"type": "integer"}}},
        "rules": {"type": "integer"},
        "frr": {"type": "number"},
        "strict": {"type": "boolean"},
        "max_states": {"type": ["integer", "null"]},
        "checks": {"type": "object",
                   "required": ["ports", "geometry", "final_labels", "not_applicable_because"],
                   "properties": {"ports": {"enum": ["checked", "not applicable"]},
                                  "geometry": {"enum": ["checked", "not applicable"]},
                                  "final_labels": {"type": "boolean"},
                                  "not_applicable_because": {"type": ["string", "null"]}}},
        "runs": {"type": "array", "items": {
            "type": "object",
            "required": ["modules", "status", "states", "transitions", "component_types", "truncated",
                         "expanded", "frontier", "properties"],
            "properties": {
                "modules": {"type": "integer"},
                "status": {"enum": ["pass", "fail", "limit"]},
                "states": {"type": "integer"},
                "transitions": {"type": "integer"},
                "component_types": {"type": "integer"},
                "truncated": {"type": "boolean"},
                "expanded": {"type": "integer"},
                "frontier": {"type": "integer"},
                "properties": {"type": "array", "items": {
                    "type": "object",
                    "required": ["name", "verdict", "figure", "details", "numbers", "trace"],
                    "properties": {
                        "name": {"enum": ["safety", "completion", "stability", "single-irreversible",
                                          "reversibility", "lint"]},
                        "verdict": {"enum": ["pass", "fail", "unknown", "warn"]},
                        "figure": {"type": "string"},
                        "details": {"type": "array", "items": {"type": "string"}},
                        "numbers": {"type": "object"},
                        "trace": {"oneOf": [{"type": "null"}, {
                            "type": "object", "required": ["steps", "state"],
                            "properties": {"steps": {"type": "array", "items": _STEP}, "state": _STATE}}]},
                    }}},
            }}},
        "all_n": {"oneOf": [{"type": "null"}, {
            "type": "object", "required": ["places", "transitions", "from_n", "proved", "claims",
                                           "deadlock_witness"],
            "properties": {
                "places": {"type": "integer"},
                "transitions": {"type": "integer"},
                "from_n": {"type": ["integer", "null"]},
                "proved": {"type": "boolean"},
                "claims": {"type": "array", "items": {
                    "type": "object", "required": ["name", "verdict", "text", "from_n", "details"],
                    "properties": {"name": {"type": "string"},
                                   "verdict": {"enum": ["proved", "fail", "unproved", "warn"]},
                                   "text": {"type": "string"},
                                   "from_n": {"type": ["integer", "null"]},
                                   "details": {"type": "array", "items": {"type": "string"}}}}},
                "deadlock_witness": {"oneOf": [{"type": "null"}, {
                    "type": "object", "required": ["modules", "marking"],
                    "properties": {"modules": {"type": "integer"},
                                   "marking": {"type": "array", "items": {"type": "array"}}}}]},
            }}]},
        "every_n": {"type": "boolean"},
        "verdict": {"enum": ["pass", "fail", "limit"]},
        "exit_code": {"enum": [0, 1, 3]},
    },
}
