"""The import rules of docs/architecture.md: layers import downwards only, no private names across
packages, no import cycles (lazy imports count), heavy dependencies load on use."""

from __future__ import annotations

import ast
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import networkx as nx

from tests.conftest import ROOT

PACKAGE = ROOT / "ggc"

#: The foundation: every package may import these (and they import only each other).
FOUNDATION = ("ggc.diagnostics", "ggc.errorcodes", "ggc.ports", "ggc.inputs", "ggc.output",
              "ggc.plotting", "ggc._lazy", "ggc.version", "ggc.randtree", "ggc.progress")

#: docs/architecture.md's table: what each library package may import besides the foundation
#: (and itself).
ALLOWED: dict[str, tuple[str, ...]] = {
    "ggc.dsl": ("ggc.rules",),
    "ggc.rules": (),
    "ggc.compile": ("ggc.dsl", "ggc.rules"),
    "ggc.pipeline": ("ggc.dsl", "ggc.rules", "ggc.compile", "ggc.layout"),
    "ggc.model": ("ggc.rules",),
    "ggc.verify": ("ggc.model", "ggc.rules", "ggc.pipeline"),
    "ggc.analyze": ("ggc.model", "ggc.rules"),
    "ggc.layout": ("ggc.rules",),
    "ggc.sim": ("ggc.model", "ggc.rules", "ggc.layout"),
    "ggc.emit": ("ggc.model", "ggc.rules", "ggc.layout", "ggc.verify", "ggc.analyze", "ggc.sim"),
    "ggc.experiments": ("ggc.pipeline", "ggc.rules", "ggc.model", "ggc.sim", "ggc.analyze", "ggc.layout", "ggc.emit"),
}


def _module(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")


MODULES = {_module(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(name: str) -> str | None:
    """The module a dotted import name lands in (``ggc.x.y`` is module ``ggc.x`` when y is a
    name defined there)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _imports(path: Path) -> Iterator[tuple[int, str, tuple[str, ...]]]:
    """(line, module, names) of every ggc import in a file at any depth, except those under
    ``if TYPE_CHECKING:``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    typing_only: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            typing_only.update(id(n) for n in ast.walk(node))
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "ggc":
                    yield node.lineno, alias.name, ()
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split(".")[0] == "ggc":
                yield node.lineno, node.module, tuple(alias.name for alias in node.names)


def _package(module: str) -> str:
    """The top-level package of a ggc module (``ggc.sim.kinematic.world`` → ``ggc.sim``)."""
    return ".".join(module.split(".")[:2])


def _targets(module: str, names: tuple[str, ...]) -> list[str]:
    found = [_resolve(f"{module}.{n}") for n in names] if names else [_resolve(module)]
    return [t for t in found if t is not None]


def test_layers_import_downwards_only() -> None:
    offending = []
    for mod, path in MODULES.items():
        pkg = _package(mod)
        if pkg in ("ggc", "ggc.commands", "ggc.__main__", "ggc.testing", "ggc.nx"):
            continue  # the public API and the command layer sit on top
        allowed = FOUNDATION + ALLOWED.get(pkg, ()) + (pkg,)
        for line, imported, names in _imports(path):
            for target in _targets(imported, names):
                if _package(target) not in allowed and target not in allowed:
                    offending.append(f"{path.relative_to(ROOT)}:{line}: {pkg} imports {target}")
    assert not offending, "imports that go up or sideways (docs/architecture.md):\n" + "\n".join(offending)


def test_every_library_package_is_in_the_table() -> None:
    packages = {_package(m) for m in MODULES} - {"ggc", "ggc.commands", "ggc.__main__", "ggc.testing", "ggc.nx"}
    assert packages <= set(ALLOWED) | set(FOUNDATION)


def test_no_private_names_across_packages() -> None:
    offending = []
    for mod, path in MODULES.items():
        for line, imported, names in _imports(path):
            if _package(imported) == _package(mod):
                continue
            private = [n for n in names if n.startswith("_") and not n.endswith("__")]
            if private or any(part.startswith("_") and part != "__main__" for part in imported.split(".")[1:]
                              if part != "_lazy"):
                offending.append(f"{path.relative_to(ROOT)}:{line}: {imported} {private}")
    assert not offending, "private names used outside their package:\n" + "\n".join(offending)


def test_no_import_cycles() -> None:
    g: nx.DiGraph = nx.DiGraph()
    for mod, path in MODULES.items():
        for _line, imported, names in _imports(path):
            for target in _targets(imported, names):
                if target != mod:
                    g.add_edge(mod, target)
    cycles = [" -> ".join(c) for c in nx.simple_cycles(g)]
    assert not cycles, "import cycles:\n" + "\n".join(cycles[:20])


def test_building_the_parser_loads_no_heavy_dependency() -> None:
    code = ("import sys\nfrom ggc.commands.main import build_parser\nbuild_parser()\n"
            "print(' '.join(m for m in ('numpy', 'scipy', 'matplotlib', 'z3') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == ""
