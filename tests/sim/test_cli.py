"""``ggc simulate``, ``sweep``, ``experiment`` and ``export`` from the command line."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest

from ggc.cli import main
from ggc.sim.results import FORMAT, load_results
from tests.sim.helpers import GRAMMARS

HEX = str(GRAMMARS / "hexapod.gg")
SNAKE = str(GRAMMARS / "snake5.gg")


def run(*argv: str) -> int:
    return main(list(argv))


def test_simulate_writes_ggc_sim_1_and_a_plot(tmp_path: Path) -> None:
    out, png = tmp_path / "r.json", tmp_path / "p.png"
    assert run("simulate", HEX, "--engine", "thesis", "--trials", "5", "--seed", "1", "--frr", "6",
               "--out", str(out), "--plot", str(png), "-q") == 0
    doc = load_results(str(out))
    assert doc["format"] == FORMAT
    p = doc["parameters"]
    assert (p["engine"], p["modules"], p["frr"], p["trials"], p["seed"], p["time_unit"]) == \
        ("thesis", 23, 6, 5, 1, "frames")
    assert [t["seed"] for t in doc["trials"]] == [1, 2, 3, 4, 5]
    s = doc["summary"]
    assert s["completed"] == 5 and s["yield"] == 1.0
    assert s["ci95"][0] < s["mean"] < s["ci95"][1]
    for t in doc["trials"]:
        assert t["completed"] and t["time"] > 0
        assert set(t["applications"]) >= {"construct", "destroy", "communicate"}
        assert len(t["series"]["time"]) == len(t["series"]["largest"]) == len(t["series"]["histogram"])
        assert t["series"]["largest"][-1] == 23
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_same_command_gives_byte_identical_results(tmp_path: Path) -> None:
    a, b, c = tmp_path / "a.json", tmp_path / "b.json", tmp_path / "c.json"
    args = ["simulate", HEX, "--engine", "ssa", "--trials", "4", "--seed", "9", "--asa", "--msi", "2",
            "--mpp", "0.5", "--psplit", "0.5", "-q"]
    assert run(*args, "--out", str(a)) == 0
    assert run(*args, "--out", str(b)) == 0
    assert run(*args, "--out", str(c), "--jobs", "2") == 0
    assert a.read_bytes() == b.read_bytes() == c.read_bytes()


def test_a_trial_reruns_from_its_seed(tmp_path: Path) -> None:
    many, one = tmp_path / "many.json", tmp_path / "one.json"
    assert run("simulate", HEX, "--trials", "4", "--seed", "20", "--out", str(many), "-q") == 0
    assert run("simulate", HEX, "--trials", "1", "--seed", "22", "--out", str(one), "-q") == 0
    assert json.loads(many.read_text())["trials"][2] == json.loads(one.read_text())["trials"][0]


def test_simulate_reads_rules_json(tmp_path: Path) -> None:
    rules = tmp_path / "rules.json"
    assert run("compile", SNAKE, "-o", str(rules), "-q") == 0
    out = tmp_path / "r.json"
    assert run("simulate", str(rules), "--modules", "7", "--frr", "2", "--trials", "3", "--out", str(out), "-q") == 0
    doc = json.loads(out.read_text())
    assert doc["parameters"]["modules"] == 7 and doc["parameters"]["frr"] == 2


def test_time_limit_and_null_times(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    assert run("simulate", HEX, "--frr", "1", "--trials", "2", "--max-time", "30", "--out", str(out),
               "--no-series", "-q") == 0
    doc = json.loads(out.read_text())
    assert [t["time"] for t in doc["trials"]] == [None, None]
    assert doc["summary"]["yield"] == 0.0 and doc["summary"]["mean"] is None
    assert "series" not in doc["trials"][0]


@pytest.mark.parametrize("argv", [
    ["--msi", "5"],                 # ASA parameters without --asa
    ["--asa", "--mpp", "1.5"],      # not a probability
    ["--trials", "0"],
    ["--modules", "1"],
    ["--engine", "nope"],
    ["--plot", "x.svg"],
])
def test_usage_errors_exit_2(tmp_path: Path, argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert run("simulate", SNAKE, "--out", str(tmp_path / "r.json"), *argv) == 2
    assert "[usage]" in capsys.readouterr().err


def test_missing_input_is_an_input_error(tmp_path: Path) -> None:
    assert run("simulate", str(tmp_path / "nope.gg"), "--out", str(tmp_path / "r.json")) == 1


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
    assert local.read_text() == remote.read_text()


def test_experiment_fig52_quick(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run("experiment", "fig5.2", "--out-dir", str(tmp_path), "--max-time", "100000") == 0
    assert (tmp_path / "fig5.2.png").exists() and (tmp_path / "fig5.2.json").exists()
    assert "fig5.2" in capsys.readouterr().out


def test_experiment_sweep_quick(tmp_path: Path) -> None:
    assert run("experiment", "fig5.5", "--out-dir", str(tmp_path), "--trials", "1", "--max-time", "20000",
               "--jobs", "2") == 0
    rows = list(csv.DictReader(io.StringIO((tmp_path / "fig5.5.csv").read_text())))
    assert len(rows) == 6 * 4


def test_export_bngl_and_kappa(tmp_path: Path) -> None:
    b, k = tmp_path / "m.bngl", tmp_path / "m.ka"
    assert run("export", "--bngl", HEX, "-o", str(b)) == 0
    text = b.read_text()
    assert "begin reaction rules" in text and "S0() 23" in text and "Molecules Complete" in text
    assert run("export", "--kappa", HEX, "-o", str(k)) == 0
    assert "%init: 23 S0()" in k.read_text()


def test_results_follow_the_published_schema(tmp_path: Path) -> None:
    import jsonschema

    schema = json.loads((Path(__file__).resolve().parents[2] / "docs" / "sim.schema.json").read_text())
    for extra in ([], ["--asa", "--msi", "20", "--mpp", "0.5"], ["--engine", "ssa", "--max-time", "0.5"]):
        out = tmp_path / "r.json"
        assert run("simulate", HEX, "--trials", "2", "--out", str(out), "-q", *extra) == 0
        jsonschema.validate(json.loads(out.read_text()), schema)
    bad = json.loads(out.read_text())
    bad["trials"][0]["completed"] = "yes"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)


def test_experiment_names_match_the_registry() -> None:
    import ggc.sim.kinematic.experiments  # noqa: F401
    from ggc.sim.command import EXPERIMENT_NAMES
    from ggc.sim.experiments import EXPERIMENTS

    assert tuple(EXPERIMENTS) == EXPERIMENT_NAMES


def test_results_file_is_optional(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # without --out the trials still run and the summary is printed; nothing else is written
    assert run("simulate", SNAKE, "--trials", "2", "--seed", "3") == 0
    assert "2/2 trials completed" in capsys.readouterr().err
