"""Research-software conventions hold together: the installed metadata, LICENSE, CITATION.cff and
the changelog agree on the name, the version and the licence, and the citation names the thesis."""

from __future__ import annotations

import importlib.metadata
import re

import pytest

import ggc
from tests.conftest import ROOT

DISTRIBUTION = "ggc-robotics"


def test_the_distribution_is_ggc_robotics_and_installs_the_ggc_package_and_command() -> None:
    meta = importlib.metadata.metadata(DISTRIBUTION)
    assert meta["Version"] == ggc.__version__
    assert DISTRIBUTION in importlib.metadata.packages_distributions().get("ggc", [])
    scripts = {e.name: e.value for e in importlib.metadata.entry_points(group="console_scripts")
               if e.dist is not None and e.dist.name == DISTRIBUTION}
    assert scripts == {"ggc": "ggc.commands.main:entry"}


def test_the_licence_file_is_the_mit_licence_the_metadata_declares() -> None:
    meta = importlib.metadata.metadata(DISTRIBUTION)
    assert meta["License"] == "MIT"
    assert "License :: OSI Approved :: MIT License" in meta.get_all("Classifier", [])
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License\n") and "Permission is hereby granted, free of charge" in text


def test_the_citation_cites_this_version_of_ggc_and_the_thesis() -> None:
    yaml = pytest.importorskip("yaml")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["version"] == ggc.__version__ and cff["license"] == "MIT"
    assert cff["title"].startswith("ggc:") and cff["authors"]
    (thesis,) = [r for r in cff["references"] if r["type"] == "thesis"]
    assert thesis["title"] == "Self Assembly of Modular Robots with Finite Number of Modules Using Graph Grammar"
    assert thesis["authors"] == [{"family-names": "Rai", "given-names": "Vijeth"}]
    assert "Nikolaus Correll" in thesis["notes"]


def test_the_changelog_has_a_section_for_this_version() -> None:
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    versions = re.findall(r"^## (\S+)", text, flags=re.MULTILINE)
    assert ggc.__version__ in versions
    assert versions[0] in ("Unreleased", ggc.__version__)
