"""``ggc simulate``: ggc-sim/1 results, seeds, plots, usage errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ggc.commands.main import main
from ggc.sim.results import FORMAT, load_results
from tests.conftest import GRAMMARS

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
    ["--plot", "x.jpg"],            # not a figure format
    ["--dpi", "5000"],              # past the largest dpi
])
def test_usage_errors_exit_2(tmp_path: Path, argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert run("simulate", SNAKE, "--out", str(tmp_path / "r.json"), *argv) == 2
    assert "[usage]" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--engine", "kinematic-reference", "--loss", "0.1"], "--loss is the firmware world's: it needs --engine kinematic"),
    (["--engine", "ssa", "--radio-range", "5"], "--radio-range is the firmware world's"),
    (["--engine", "kinematic-ps", "--occlusion"], "--occlusion is the firmware world's"),
    (["--engine", "kinematic", "--loss", "1.5"], "a probability is in [0, 1]"),
    (["--engine", "kinematic", "--latency", "-1"], "0 or more"),
    (["--engine", "kinematic", "--radio-range", "0"], "--radio-range"),
    (["--engine", "kinematic", "--latency", "1e308"], "latency must be a number >= 0 of at most"),
])
def test_the_radio_is_the_firmware_worlds(tmp_path: Path, argv: list[str], message: str,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    assert run("simulate", SNAKE, "--out", str(tmp_path / "r.json"), *argv) == 2
    err = capsys.readouterr().err
    assert "[usage]" in err and message in err and not (tmp_path / "r.json").exists()


def test_loss_latency_and_range_shape_the_firmware_world_and_are_recorded(tmp_path: Path) -> None:
    """snake5 among 8 modules with ASA: radio messages are sent; with loss, latency and a range
    fewer of them arrive, and the results file records the radio it ran with."""
    base = ["simulate", SNAKE, "--engine", "kinematic", "--modules", "8", "--asa", "--msi", "20",
            "--seed", "3", "--max-time", "300", "--no-series"]
    assert run(*base, "--out", str(tmp_path / "a.json")) == 0
    assert run(*base, "--loss", "0.3", "--latency", "0.5", "--radio-range", "4", "--occlusion",
               "--out", str(tmp_path / "b.json")) == 0
    a, b = (json.loads((tmp_path / f).read_text()) for f in ("a.json", "b.json"))
    kin = b["reproduce"]["kinematic"]
    assert (kin["loss"], kin["latency"], kin["radio_range"], kin["occlusion"]) == (0.3, 0.5, 4, True)
    assert a["reproduce"]["kinematic"]["loss"] == 0.0
    ma, mb = a["trials"][0]["messages"], b["trials"][0]["messages"]
    assert ma["sent"] > 0 and mb["sent"] > 0  # copies received per message sent: fewer
    assert mb["received"] / mb["sent"] < ma["received"] / ma["sent"]


def test_missing_input_is_an_input_error(tmp_path: Path) -> None:
    assert run("simulate", str(tmp_path / "nope.gg"), "--out", str(tmp_path / "r.json")) == 1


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


def test_results_file_is_optional(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # without --out the trials still run and the summary is printed; nothing else is written
    assert run("simulate", SNAKE, "--trials", "2", "--seed", "3") == 0
    assert "2/2 trials completed" in capsys.readouterr().err
