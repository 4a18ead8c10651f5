"""The registry of diagnostic codes (ggc/errorcodes.py): every code used anywhere in ggc is
registered, every registered code is used, docs/diagnostics.md lists them all, and the exit
status a command ends with follows from the codes alone."""

from __future__ import annotations

import ast
from collections.abc import Iterator

import ggc.errorcodes as codes
from ggc.errorcodes import EXIT_INPUT, EXIT_USAGE, REGISTRY, SECTIONS, exit_status
from tests.conftest import ROOT

PACKAGE = ROOT / "ggc"
DOC = ROOT / "docs" / "diagnostics.md"
MARK_START = "<!-- codes: generated from ggc.errorcodes.REGISTRY (pytest --update-golden rewrites it) -->"
MARK_END = "<!-- end of codes -->"
#: Where a call takes its diagnostic code: the positional index (after self), or the keyword.
MAKERS = {"Diagnostic": 1, "Violation": 0}


def _callee(call: ast.Call) -> str | None:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None


def _code_argument(call: ast.Call, index: int) -> ast.expr | None:
    for k in call.keywords:
        if k.arg == "code":
            return k.value
    return call.args[index] if len(call.args) > index else None


def _helpers(tree: ast.Module) -> dict[str, tuple[int, ast.expr | None]]:
    """Functions of a module that pass their ``code`` parameter on to a Diagnostic or Violation:
    the parameter's position (self excluded) and its default."""
    out: dict[str, tuple[int, ast.expr | None]] = {}
    for fn in ast.walk(tree):
        if not isinstance(fn, ast.FunctionDef):
            continue
        params = [a.arg for a in fn.args.posonlyargs + fn.args.args]
        if "code" not in params:
            continue
        passes_it_on = any(
            isinstance(c, ast.Call) and _callee(c) in MAKERS
            and isinstance(arg := _code_argument(c, MAKERS[_callee(c) or ""]), ast.Name) and arg.id == "code"
            for c in ast.walk(fn))
        if not passes_it_on:
            continue
        i = params.index("code")
        k = i - (len(params) - len(fn.args.defaults))
        out[fn.name] = (i - (params[0] in ("self", "cls")), fn.args.defaults[k] if k >= 0 else None)
    return out


def _resolve(node: ast.expr, where: str) -> str | None:
    """The code an expression names: a constant of ggc.errorcodes; None for a ``code`` passed
    through (a helper's parameter, another diagnostic's ``.code``). A string literal fails: call
    sites name the constant, so that a typo is a NameError, not a new code."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        raise AssertionError(f"{where}: the diagnostic code {node.value!r} is a string literal; use "
                             f"ggc.errorcodes.{node.value.upper().replace('-', '_')}")
    name = node.id if isinstance(node, ast.Name) else node.attr if isinstance(node, ast.Attribute) else None
    if name == "code":
        return None
    if name is not None and isinstance(getattr(codes, name, None), str) and name.isupper():
        return str(getattr(codes, name))
    raise AssertionError(f"{where}: cannot tell which diagnostic code {ast.unparse(node)} is; use a "
                         "constant of ggc.errorcodes")


def used_codes() -> Iterator[tuple[str, str]]:
    """(code, file:line) for every diagnostic code written in ggc's sources."""
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        rel = path.relative_to(ROOT)
        helpers = _helpers(tree)
        for name, (_, default) in helpers.items():
            if default is not None:
                code = _resolve(default, f"{rel}: default of {name}")
                if code is not None:
                    yield code, f"{rel} ({name})"
        for call in ast.walk(tree):
            if not isinstance(call, ast.Call):
                continue
            callee = _callee(call)
            index = MAKERS.get(callee or "", helpers.get(callee or "", (None, None))[0])
            if index is None:
                continue
            arg = _code_argument(call, index)
            if arg is not None:
                code = _resolve(arg, f"{rel}:{call.lineno}")
                if code is not None:
                    yield code, f"{rel}:{call.lineno}"


def test_every_code_used_in_ggc_is_registered() -> None:
    unregistered = sorted({f"{code} ({where})" for code, where in used_codes() if code not in REGISTRY})
    assert not unregistered, "register these codes in ggc/errorcodes.py: " + ", ".join(unregistered)


def test_every_registered_code_is_used() -> None:
    used = {code for code, _ in used_codes()}
    assert sorted(set(REGISTRY) - used) == []


def test_the_scan_sees_constants_and_helpers() -> None:
    found = {code: where for code, where in used_codes()}
    assert found["self-loop"].startswith("ggc/dsl/lower.py:")            # a constant
    places = {where for code, where in used_codes() if code == "output-unwritable"}
    assert any(w.startswith("ggc/output.py:") for w in places)           # another module's
    assert "(error)" in found["bad-rules"]                               # a helper's default
    assert found["target-tree"].startswith("ggc/rules/check.py:")        # a Violation


def test_the_codes_are_stable_kebab_case_with_a_one_line_description() -> None:
    for code, entry in REGISTRY.items():
        assert entry.code == code
        assert code == code.lower() and " " not in code and "_" not in code, code
        assert entry.description and "\n" not in entry.description, code
        assert entry.section in SECTIONS and entry.exit_status in (EXIT_INPUT, EXIT_USAGE), code
        constant = code.upper().replace("-", "_")
        assert getattr(codes, constant) == code, f"{code} should be ggc.errorcodes.{constant}"


def test_exit_status_follows_from_the_codes() -> None:
    assert exit_status(["cycle", "self-loop"]) == EXIT_INPUT
    assert exit_status(["usage"]) == EXIT_USAGE
    assert exit_status(["cycle", "unknown-target"]) == EXIT_USAGE  # a wrong command line first
    assert exit_status(["not-a-code"]) == EXIT_INPUT


def codes_table() -> str:
    """The part of docs/diagnostics.md that lists the registry."""
    lines = [MARK_START]
    for section in SECTIONS:
        lines += ["", f"### {section[0].upper()}{section[1:]}", "", "| code | exit | what is wrong |",
                  "|---|---|---|"]
        lines += [f"| `{e.code}` | {e.exit_status} | {e.description} |"
                  for e in REGISTRY.values() if e.section == section]
    lines += ["", MARK_END]
    return "\n".join(lines)


def test_the_documentation_lists_the_registry(update_golden: bool) -> None:
    text = DOC.read_text(encoding="utf-8")
    start, end = text.index(MARK_START), text.index(MARK_END) + len(MARK_END)
    if update_golden:
        DOC.write_text(text[:start] + codes_table() + text[end:], encoding="utf-8")
        return
    assert text[start:end] == codes_table(), "docs/diagnostics.md is stale: run pytest --update-golden"
