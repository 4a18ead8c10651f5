"""The command layer sits on top: no library module imports it (ggc.__main__, ``python -m ggc``,
is part of it), and it uses only the public names of the library."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

from tests.conftest import ROOT

PACKAGE = ROOT / "ggc"
COMMAND_LAYER = ("ggc.commands", "ggc.__main__")


def _module(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")


def _imports(path: Path) -> Iterator[tuple[int, str, tuple[str, ...]]]:
    """(line, module, names) for every import in a file, at any depth (lazy imports included)."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, ()
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.lineno, node.module, tuple(alias.name for alias in node.names)


def _in(module: str, packages: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in packages)


def test_no_library_module_imports_the_command_layer() -> None:
    offending = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if _in(_module(path), COMMAND_LAYER):
            continue
        for line, module, names in _imports(path):
            targets = [module] + [f"{module}.{n}" for n in names]
            if any(_in(t, COMMAND_LAYER) for t in targets):
                offending.append(f"{path.relative_to(ROOT)}:{line}: {module}")
    assert not offending, "library modules import the command layer: " + "; ".join(offending)


def test_the_command_layer_uses_only_public_names_of_the_library() -> None:
    offending = []
    for path in sorted((PACKAGE / "commands").rglob("*.py")):
        for line, module, names in _imports(path):
            if _in(module, ("ggc.commands",)):
                continue
            private = [n for n in names if n.startswith("_") and not n.endswith("__")]
            if private or any(part.startswith("_") for part in module.split(".")[1:]):
                offending.append(f"{path.relative_to(ROOT)}:{line}: {module} {private}")
    assert not offending, "; ".join(offending)
