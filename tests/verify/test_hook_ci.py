"""The GitHub Actions job of docs/verify.md, run as written: it installs ggc from its repository
(PyPI's ``ggc`` is an unrelated package) and verifies every target of every file in grammars/."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import tomllib
import yaml

from tests.conftest import GRAMMARS, ROOT

DOC = ROOT / "docs" / "verify.md"


def job() -> dict[str, Any]:
    """The job of the documented workflow (the first YAML block after its heading)."""
    text = DOC.read_text(encoding="utf-8")
    start = text.index("```yaml\n", text.index("### A GitHub Actions job")) + len("```yaml\n")
    workflow = yaml.safe_load(text[start:text.index("```", start)])
    jobs = workflow["jobs"]
    assert list(jobs) == ["verify"]
    found: dict[str, Any] = jobs["verify"]
    return found


def runs() -> list[str]:
    return [step["run"] for step in job()["steps"] if "run" in step]


def bash(script: str, cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    """``script`` as GitHub Actions runs a ``run:`` step (bash -e)."""
    return subprocess.run(["bash", "-e", "-c", script], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=1800)


def test_the_job_installs_ggc_from_its_repository() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["name"]
    source = job()["env"]["GGC"]
    assert source.startswith(f"{project} @ git+https://github.com/")
    assert runs()[0] == 'python -m pip install "$GGC"'
    assert not any("pip install ggc" in r for r in runs())


def test_the_verify_step_reports_each_file_and_fails_when_one_fails(tmp_path: Path) -> None:
    """The verify step exactly as written, with this ggc on PATH, on a grammars/ directory of
    a passing file, a file of two targets and (second run) a file that deadlocks."""
    grammars = tmp_path / "grammars"
    grammars.mkdir()
    shutil.copy(GRAMMARS / "snake5.gg", grammars)
    (grammars / "two.gg").write_text("target a { x -- y -- z }\ntarget b { p -- q }\n")
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    step = runs()[1]
    done = bash(step, tmp_path, env)
    assert done.returncode == 0, done.stdout + done.stderr
    assert sorted(p.name for p in (tmp_path / "reports").iterdir()) == ["snake5.xml", "two.xml"]
    assert 'name="a all N"' in (tmp_path / "reports" / "two.xml").read_text()
    (grammars / "bad.gg").write_text("target bad { x -- y -- x }\n")
    done = bash(step, tmp_path, env)
    assert done.returncode == 1
    assert "bad: input error" in done.stdout  # the readable report of the file that fails
    assert 'type="input-error"' in (tmp_path / "reports" / "bad.xml").read_text()


def _snake100_decided() -> bool:
    """Whether ggc verify decides grammars/snakes.gg's snake100 without exploring 10^6 states
    (the all-N prover's default verdict, issue 12): the job runs on every target of grammars/."""
    done = subprocess.run([sys.executable, "-m", "ggc", "verify", str(GRAMMARS / "snakes.gg"), "--target",
                           "snake100", "--max-states", "1000"], capture_output=True, text=True, timeout=600)
    return done.returncode != 3


@pytest.mark.slow
def test_the_job_runs_as_written_on_the_projects_grammars(tmp_path: Path) -> None:
    """Every ``run:`` step, exactly, in a fresh virtualenv, with the repository as the install
    source, on a checkout holding this repository's grammars/."""
    if not _snake100_decided():
        pytest.skip("snake100 needs the default all-N verdict (issue 12 item 3) to be decided in CI")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=600)
    checkout = tmp_path / "checkout"
    shutil.copytree(GRAMMARS, checkout / "grammars")
    env = dict(os.environ, GGC=f"ggc-robotics @ {ROOT.as_uri()}",
               PATH=f"{venv / 'bin'}{os.pathsep}{os.environ['PATH']}")
    env.pop("PYTHONPATH", None)
    for script in runs():
        done = bash(script, checkout, env)
        assert done.returncode == 0, script + "\n" + done.stdout[-4000:] + done.stderr[-4000:]
    reports = sorted(p.stem for p in (checkout / "reports").iterdir())
    assert reports == sorted(p.stem for p in GRAMMARS.glob("*.gg"))
