"""``ggc sweep``: the tidy CSV, its agreement with simulate, and a Dask cluster."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable
from pathlib import Path

import pytest

from ggc.commands.main import main
from tests.conftest import GRAMMARS

HEX = str(GRAMMARS / "hexapod.gg")
SNAKE = str(GRAMMARS / "snake5.gg")


def run(*argv: str) -> int:
    return main(list(argv))


def test_sweep_writes_a_tidy_csv_and_plot(tmp_path: Path) -> None:
    out, png = tmp_path / "s.csv", tmp_path / "s.png"
    assert run("sweep", HEX, "--frr", "4,8", "--msi", "50,200", "--mpp", "1,0.5", "--trials", "3", "--max-time", "30000",
               "--seed", "5", "--jobs", "2", "--out", str(out), "--plot", str(png)) == 0
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert len(rows) == 2 * 2 * 2 * 3
    assert {r["frr"] for r in rows} == {"4", "8"} and {r["mpp"] for r in rows} == {"1", "0.5"}
    assert {r["seed"] for r in rows} == {"5", "6", "7"}
    assert png.exists()
    # A sweep row is the simulate trial with the same parameters and seed.
    one = tmp_path / "one.json"
    assert run("simulate", HEX, "--frr", "8", "--asa", "--msi", "200", "--mpp", "0.5", "--seed", "6",
               "--out", str(one), "-q") == 0
    t = json.loads(one.read_text())["trials"][0]
    row = next(r for r in rows if (r["frr"], r["msi"], r["mpp"], r["seed"]) == ("8", "200", "0.5", "6"))
    assert float(row["time"]) == t["time"] and int(row["steps"]) == t["steps"]


def test_sweep_on_a_local_dask_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    local, remote = tmp_path / "local.csv", tmp_path / "dask.csv"
    args = ["sweep", SNAKE, "--frr", "2,4", "--modules", "5,6", "--trials", "4", "--seed", "3"]
    assert run(*args, "--out", str(local)) == 0
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        assert run(*args, "--dask", cluster.scheduler_address, "--out", str(remote)) == 0
        # Progress arrives trial by trial as the cluster finishes them.
        from ggc.pipeline import compile_source
        from ggc.sim.sweep import Grid, run_sweep

        seen: list[int] = []
        run_sweep(compile_source(SNAKE).ruleset, "thesis", Grid(frr=(2.0,), modules=(5,)), 4, 1, None,
                  dask=cluster.scheduler_address, progress=lambda done, total: seen.append(done))
        assert seen == [1, 2, 3, 4]
    assert local.read_text() == remote.read_text()


@pytest.mark.slow
def test_a_kinematic_sweep_on_dask_worker_processes_runs_the_firmware(tmp_path: Path) -> None:
    """Dask's worker processes start before the command installs the firmware source: each
    task carries it, and the results equal a local run's."""
    distributed = pytest.importorskip("distributed")
    local, remote = tmp_path / "local.csv", tmp_path / "dask.csv"
    args = ["sweep", SNAKE, "--engine", "kinematic", "--modules", "6", "--trials", "2", "--seed", "1",
            "--max-time", "60", "--progress", "never"]
    assert run(*args, "--out", str(local)) == 0
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        assert run(*args, "--dask", cluster.scheduler_address, "--out", str(remote)) == 0
    assert local.read_text() == remote.read_text()


def test_dask_without_distributed_says_how_to_install_it(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(__import__("sys").modules, "distributed", None)  # import fails
    out = tmp_path / "s.csv"
    assert run("sweep", SNAKE, "--frr", "2", "--trials", "1", "--dask", "tcp://127.0.0.1:8786", "--out", str(out)) == 1
    err = capsys.readouterr().err
    assert "[dask-missing]" in err and "pip install 'ggc-robotics[dask]'" in err and "Traceback" not in err
    assert not out.exists()


def test_an_unreachable_dask_scheduler_is_a_clear_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("distributed")
    import ggc.sim.sweep

    monkeypatch.setattr(ggc.sim.sweep, "DASK_CONNECT_TIMEOUT", 2.0)
    out = tmp_path / "s.csv"
    assert run("sweep", SNAKE, "--frr", "2", "--trials", "1", "--dask", "tcp://127.0.0.1:9", "--out", str(out)) == 1
    err = capsys.readouterr().err
    assert "[dask-unreachable]" in err and "tcp://127.0.0.1:9" in err and "Traceback" not in err
    assert not out.exists()


def _interrupting(k: int) -> type:
    """A progress display whose callback stops the sweep (Ctrl-C) at the k-th finished trial."""
    class Display:
        def __init__(self, mode: str) -> None:
            pass

        def __enter__(self) -> Display:
            return self

        def __exit__(self, *exc: object) -> None:
            pass

        def __call__(self, label: str) -> Callable[[int, int], None]:
            def progress(done: int, total: int) -> None:
                if done >= k:
                    raise KeyboardInterrupt
            return progress

    return Display


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_an_interrupted_sweep_resumes_without_losing_finished_trials(
        jobs: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import ggc.commands.sweep

    args = ["sweep", SNAKE, "--frr", "2,4", "--modules", "5,6", "--trials", "5", "--seed", "3", "--jobs", jobs]
    whole, out = tmp_path / "whole.csv", tmp_path / "s.csv"
    assert run(*args, "--out", str(whole)) == 0
    monkeypatch.setattr(ggc.commands.sweep, "ProgressDisplay", _interrupting(7))
    assert run(*args, "--out", str(out)) == 130
    assert "run the same command with --resume" in capsys.readouterr().err
    journal = tmp_path / "s.csv.partial"
    assert not out.exists() and len(journal.read_text().splitlines()) == 1 + 7
    # Without --resume the finished trials are not thrown away.
    assert run(*args, "--out", str(out)) == 1
    assert "[sweep-journal]" in capsys.readouterr().err and len(journal.read_text().splitlines()) == 8
    # Another sweep's journal is not taken for this one's.
    assert run(*args[:-4], "--seed", "4", "--jobs", jobs, "--out", str(out), "--resume") == 1
    assert "another sweep" in capsys.readouterr().err
    monkeypatch.undo()
    ran: list[int] = []
    real = ggc.sim.sweep.run_trial

    def counting(trial: object) -> object:
        ran.append(1)
        return real(trial)  # type: ignore[arg-type]

    if jobs == "1":
        monkeypatch.setattr(ggc.sim.sweep, "run_trial", counting)
    assert run(*args, "--out", str(out), "--resume") == 0
    assert out.read_bytes() == whole.read_bytes() and not journal.exists()
    if jobs == "1":
        assert len(ran) == 20 - 7


def test_a_journal_resumes_when_the_input_has_moved(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import shutil

    import ggc.commands.sweep

    first, moved = tmp_path / "a" / "snake5.gg", tmp_path / "b" / "renamed.gg"
    for p in (first, moved):
        p.parent.mkdir()
    shutil.copy(SNAKE, first)
    shutil.copy(SNAKE, moved)
    whole, out = tmp_path / "whole.csv", tmp_path / "s.csv"
    grid = ["--frr", "2,4", "--trials", "3", "--seed", "1"]
    assert run("sweep", str(first), *grid, "--out", str(whole)) == 0
    monkeypatch.setattr(ggc.commands.sweep, "ProgressDisplay", _interrupting(2))
    assert run("sweep", str(first), *grid, "--out", str(out)) == 130
    monkeypatch.undo()
    assert run("sweep", str(moved), *grid, "--out", str(out), "--resume") == 0
    assert out.read_bytes() == whole.read_bytes()
