"""The Python API's front door: ``python -m ggc`` is the ggc command; ``ggc`` offers the main
entry points (each resolving to its module's object) without loading the heavy libraries; every
module lists what it offers in ``__all__``; the examples in the public docstrings run."""

from __future__ import annotations

import ast
import doctest
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import ggc
from tests.conftest import GRAMMARS, ROOT


def _python_m_ggc(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ggc", *args], capture_output=True, text=True, cwd=cwd)


def test_python_dash_m_ggc_is_the_ggc_command(tmp_path: Path) -> None:
    proc = _python_m_ggc("--version")
    assert proc.returncode == 0 and proc.stdout == f"ggc {ggc.__version__}\n"
    proc = _python_m_ggc("compile", str(GRAMMARS / "snake5.gg"), "-o", "-")
    assert proc.returncode == 0 and '"format": "ggc-rules/1"' in proc.stdout
    # Exit statuses and diagnostics come through unchanged.
    proc = _python_m_ggc("compile", "missing.gg", cwd=tmp_path)
    assert proc.returncode == 1 and "[file-not-found]" in proc.stderr and "Traceback" not in proc.stderr
    proc = _python_m_ggc()
    assert proc.returncode == 2 and proc.stderr.startswith("usage: ggc ")


@pytest.mark.parametrize("module", ["ggc.nx"])
def test_the_docstring_examples_run(module: str) -> None:
    results = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert results.attempted > 0 and results.failed == 0


def test_every_public_name_of_ggc_resolves_to_its_modules_object() -> None:
    import ggc.nx
    import ggc.pipeline
    import ggc.verify.properties

    assert len(set(ggc.__all__)) == len(ggc.__all__)
    for name in ggc.__all__:
        assert getattr(ggc, name) is not None, name
    assert ggc.compile_graph is ggc.nx.compile_graph and ggc.verify_run is ggc.verify.properties.verify_run
    assert ggc.compile_source is ggc.pipeline.compile_source
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        ggc.no_such_name  # type: ignore[attr-defined]  # noqa: B018


def test_importing_ggc_loads_none_of_the_heavy_libraries() -> None:
    heavy = ["numpy", "scipy", "z3", "networkx", "matplotlib", "hypothesis"]
    proc = subprocess.run([sys.executable, "-c", "import sys, ggc; "
                           f"print([m for m in {heavy!r} if m in sys.modules])"],
                          capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "[]"


def _modules() -> list[str]:
    out = []
    for path in sorted((ROOT / "ggc").rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__main__":
            continue
        out.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return out


@pytest.mark.parametrize("module", _modules())
def test_every_module_says_what_it_offers(module: str) -> None:
    """A module that defines public names lists them in ``__all__``, and every name listed is
    there (lazy exports included)."""
    path = ROOT / Path(*module.split("."))
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    tree = ast.parse(path.read_text(encoding="utf-8"))
    defined = [node.name for node in tree.body if isinstance(node, (ast.FunctionDef, ast.ClassDef))]
    defined += [t.id for node in tree.body if isinstance(node, ast.Assign) for t in node.targets
                if isinstance(t, ast.Name)]
    public = [n for n in defined if not n.startswith("_")]
    mod = importlib.import_module(module)
    if not public:
        return
    assert hasattr(mod, "__all__"), f"{module} defines {public[:5]} but no __all__"
    for name in mod.__all__:
        assert hasattr(mod, name), f"{module}.__all__ lists {name}, which it does not have"


def test_the_api_page_lists_what_ggc_offers() -> None:
    """The first row of docs/api.md's table of public names is ggc.__all__."""
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    row = next(line for line in text.splitlines() if line.startswith("| `ggc` |"))
    listed = set(re.findall(r"`([A-Za-z_]+)`", row.split("|")[2]))
    assert listed == set(ggc.__all__)
