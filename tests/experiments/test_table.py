"""The shipped experiment files: the thesis's experiments and every figure of docs/img/ are
among them, and they are installed with the package (with the grammars they read)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ggc.commands.experiment import shipped_names
from ggc.experiments.files import SHIPPED, read_experiment
from tests.conftest import ROOT

#: The thesis's experiments, as ggc experiment has always named them.
THESIS = ["fig5.2", "fig5.3", "fig5.4", "fig5.5", "fig5.5-ssa", "fig5.6", "fig5.7",
          "ps5.8", "ps5.9", "ps5.10", "kin-hexapod23", "kin-hexapod115"]


def test_the_shipped_files_are_the_checkouts_and_name_the_thesiss_experiments() -> None:
    names = shipped_names()
    assert set(THESIS) <= set(names)
    assert names == sorted(p.stem for p in (ROOT / "experiments").glob("*.toml"))
    assert all(read_experiment(os.path.join(SHIPPED, f"{n}.toml")).name == n for n in names)


def test_every_image_of_the_docs_is_an_experiment_files_output() -> None:
    outputs: set[str] = set()
    for path in (ROOT / "experiments").glob("*.toml"):
        o = read_experiment(str(path)).outputs
        outputs.update(x for x in (o.plot, o.animate) if x is not None)
    images = {p.name for p in (ROOT / "docs" / "img").iterdir()}
    assert images and images <= outputs, f"no experiment file writes {sorted(images - outputs)}"


def test_an_installed_package_carries_the_files_and_their_grammars(tmp_path: Path) -> None:
    # What a wheel holds is what build_py copies: the links followed, the files themselves.
    out = subprocess.run([sys.executable, "-c", "import setuptools; setuptools.setup()", "-q", "build_py",
                          "--build-lib", str(tmp_path)], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.fail(out.stderr)
    shipped = tmp_path / "ggc" / "experiments" / "shipped"
    assert sorted(p.stem for p in shipped.glob("*.toml")) == shipped_names()
    assert not any(p.is_symlink() for p in shipped.parent.rglob("*"))
    for path in shipped.glob("*.toml"):
        assert Path(read_experiment(str(path)).input).is_file(), path.name
