"""The located AST of a .gg file: frozen nodes, each with the span it was written at."""

from __future__ import annotations

from dataclasses import dataclass

from ggc.diagnostics import Span

__all__ = [
    "Name",
    "Port",
    "ModuleRef",
    "RangeRef",
    "InstanceRef",
    "Element",
    "Chain",
    "Setting",
    "Statement",
    "Param",
    "Target",
    "Part",
    "LabelEnd",
    "Side",
    "RuleDecl",
    "GrammarStatement",
    "Grammar",
    "Definition",
    "File",
]


@dataclass(frozen=True, slots=True)
class Name:
    text: str
    span: Span


@dataclass(frozen=True, slots=True)
class Port:
    name: Name
    span: Span


@dataclass(frozen=True, slots=True)
class Bound:
    """A range bound or part argument: an integer literal or a parameter name."""

    value: int | Name
    span: Span


@dataclass(frozen=True, slots=True)
class ModuleRef:
    """``a`` or ``a.E``."""

    name: Name
    port: Port | None
    span: Span


@dataclass(frozen=True, slots=True)
class RangeRef:
    """``s[1..n]``: the chain ``s1 -- s2 -- … -- sn``."""

    stem: Name
    low: Bound
    high: Bound
    port: Port | None
    span: Span


@dataclass(frozen=True, slots=True)
class InstanceRef:
    """``l1:leg(3)``: a fresh copy of part ``leg`` named ``l1_*``; stands for the part's root."""

    instance: Name
    part: Name
    args: tuple[Bound, ...]
    port: Port | None
    span: Span


Element = ModuleRef | RangeRef | InstanceRef


@dataclass(frozen=True, slots=True)
class Chain:
    """``e1 -- e2 -- …``: one edge per ``--``; a chain of one element just declares it."""

    elements: tuple[Element, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Setting:
    """``frr = 6``, ``modules = 23``, ``start = h``."""

    key: Name
    value: float | int | Name
    value_span: Span
    span: Span


Statement = Chain | Setting


@dataclass(frozen=True, slots=True)
class Param:
    name: Name
    default: int | None
    span: Span


@dataclass(frozen=True, slots=True)
class Target:
    name: Name
    body: tuple[Statement, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Part:
    name: Name
    params: tuple[Param, ...]
    body: tuple[Statement, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class LabelEnd:
    """One module of a rule's side: its label and, on a connected side, the port it docks at."""

    label: Name
    port: Port | None
    span: Span


@dataclass(frozen=True, slots=True)
class Side:
    """``a - b`` (``connected``) or ``a b``: the two modules a rule matches or leaves."""

    left: LabelEnd
    right: LabelEnd
    connected: bool
    span: Span


@dataclass(frozen=True, slots=True)
class RuleDecl:
    """``[name:] LHS => RHS [weight W] [irreversible] [reverses NAME]``; ``both_ways`` for
    ``<=>`` (the rule and its exact reversal). ``options`` keeps every option as written, with
    its span: ``("weight", 2)``, ``("irreversible", None)``, ``("reverses", Name)``."""

    name: Name | None
    lhs: Side
    rhs: Side
    both_ways: bool
    arrow: Span
    options: tuple[tuple[str, float | int | Name | None, Span], ...]
    span: Span


GrammarStatement = RuleDecl | Setting


@dataclass(frozen=True, slots=True)
class Grammar:
    """``grammar NAME builds TARGET { … }``: hand-written rules that assemble ``TARGET``."""

    name: Name
    builds: Name
    body: tuple[GrammarStatement, ...]
    span: Span


Definition = Target | Part | Grammar


@dataclass(frozen=True, slots=True)
class File:
    path: str
    definitions: tuple[Definition, ...]
    span: Span
