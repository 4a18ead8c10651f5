"""The ``kinematic`` engine runs the firmware world: the controller built from the rule set's
firmware (once per process, compiled once per machine), the world's parameters it takes, the
located errors of the cases it cannot run, the record of the firmware in the results, and the
progress of every kinematic run (one job and two; outputs the same with and without it)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import ggc.sim.kinematic.engine as engine_mod
from ggc.commands.main import main
from ggc.diagnostics import GgcError
from ggc.experiments.firmware import firmware_files, install
from ggc.sim.asa import ASAParams
from ggc.sim.engine import get_engine
from ggc.sim.kinematic.controller import Config
from ggc.sim.kinematic.engine import KinematicEngine, firmware_controller, run_swarm, swarm_config
from ggc.sim.kinematic.params import PLAYER_STAGE, REFERENCE_ONLY, KinematicParams
from ggc.sim.params import SimParams
from tests.conftest import GRAMMARS
from tests.sim.helpers import grammar

SNAKE = str(GRAMMARS / "snake5.gg")


@pytest.fixture(autouse=True)
def _firmware() -> None:
    install()


def test_the_kinematic_engine_is_the_firmware_world_and_the_reference_is_python() -> None:
    rs = grammar("snake5")
    p = SimParams(max_time=3600.0)
    fw = firmware_controller(rs)
    assert firmware_controller(rs) is fw  # built once per process
    got = get_engine("kinematic").run(rs, 5, p, 1)
    assert got == run_swarm(rs, 5, p, 1, fw.controller)[0]
    assert got.to_json()["kinematic"]["embedding"] == "layout"  # ggc firmware's layout
    ref = get_engine("kinematic-reference").run(rs, 5, p, 1)
    assert ref.to_json()["kinematic"]["embedding"] != "layout" or ref != got
    assert ref == engine_mod.run_world(rs, 5, p, 1)[0]
    # kinematic-ps stays on the Python decisions with the thesis's protocol.
    ps = get_engine("kinematic-ps")
    assert isinstance(ps, KinematicEngine) and not ps.firmware and ps.kparams == PLAYER_STAGE


def test_the_same_firmware_is_not_compiled_again(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GGC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(engine_mod, "_built", {})
    import ggc.sim.kinematic.controller as controller

    monkeypatch.setattr(controller, "_LOADED", {})
    rs = grammar("snake5")
    first = firmware_controller(rs)
    libs = sorted(tmp_path.glob("ggc_controller_*.so"))
    assert len(libs) == 1 and first.controller.path == libs[0]
    monkeypatch.setattr(engine_mod, "_built", {})
    monkeypatch.setattr(controller, "_LOADED", {})
    built = []
    monkeypatch.setattr(controller, "_build", lambda *a: built.append(a))
    again = firmware_controller(rs)
    assert built == [] and again.sha256 == first.sha256 and again.controller.path == libs[0]


def test_an_unwritable_cache_costs_a_temporary_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("GGC_CACHE_DIR", str(blocker / "cache"))
    monkeypatch.setattr(engine_mod, "_built", {})
    import ggc.sim.kinematic.controller as controller

    monkeypatch.setattr(controller, "_LOADED", {})
    res = get_engine("kinematic").run(grammar("snake5"), 5, SimParams(max_time=20.0), 1)
    assert res.steps == 200 and blocker.read_text() == "not a folder"


def test_no_compiler_is_a_located_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(engine_mod, "_built", {})
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    assert main(["simulate", SNAKE, "--engine", "kinematic", "--max-time", "10"]) == 1
    err = capsys.readouterr().err
    assert "[no-c-compiler]" in err and "kinematic-reference" in err and "install gcc" in err
    assert "Traceback" not in err
    # The reference engine needs none.
    assert main(["simulate", SNAKE, "--engine", "kinematic-reference", "--max-time", "10", "-q"]) == 0


def test_a_cc_that_is_no_compiler_points_to_the_reference_engine(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    # The kinematic engine has no Python twin of the controller: the way out is
    # kinematic-reference, not GGC_SIM_PYTHON (which serves the thesis kernel only).
    monkeypatch.setattr(engine_mod, "_built", {})
    fake = tmp_path / "notcc"
    fake.write_text("#!/bin/sh\nexit 3\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    assert main(["simulate", SNAKE, "--engine", "kinematic", "--max-time", "10"]) == 2  # a usage error
    err = capsys.readouterr().err
    assert "[bad-compiler]" in err and "--engine kinematic-reference" in err
    assert "GGC_SIM_PYTHON" not in err and "Traceback" not in err


def test_a_controller_that_does_not_compile_is_a_located_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(engine_mod, "_built", {})

    def broken(rs):  # type: ignore[no-untyped-def]
        files = firmware_files(rs)
        files["ggc_controller.c"] += "\nthis is not C;\n"
        return files

    monkeypatch.setattr(engine_mod, "_source", [broken])
    with pytest.raises(GgcError) as exc:
        get_engine("kinematic").run(grammar("snake5"), 5, SimParams(max_time=10.0), 1)
    assert exc.value.diagnostics[0].code == "controller-build"


def test_a_join_runs_in_the_firmware_world_and_is_a_located_error_in_the_python_one(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", str(GRAMMARS / "klavins.gg"), "--engine", "kinematic", "--max-time", "10"]) == 0
    assert main(["simulate", str(GRAMMARS / "klavins.gg"), "--engine", "kinematic-reference", "--max-time", "10"]) == 1
    err = capsys.readouterr().err
    assert "[unsupported-rule]" in err and "Traceback" not in err


def test_nothing_installed_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(engine_mod, "_built", {})
    monkeypatch.setattr(engine_mod, "_source", [])
    with pytest.raises(RuntimeError, match="set_firmware_source"):
        get_engine("kinematic").run(grammar("snake5"), 5, SimParams(max_time=10.0), 1)


def test_the_world_parameters_reach_the_controller() -> None:
    kp = KinematicParams(wander_time=(2.0, 3.0), stationary_time=(4.0, 6.0), approach_timeout=30.0,
                         rule_rate=0.25, seed_gap=2.0)
    cfg = swarm_config(SimParams(asa=ASAParams(msi=40, mpp=0.5, psplit=0.25)), kp)
    assert (cfg.wander_time, cfg.stationary_time, cfg.approach_time, cfg.edge_period, cfg.seed_gap) == \
        ((2.0, 3.0), (4.0, 6.0), 30.0, 4.0, 2.0)
    assert (cfg.msi, cfg.mpp, cfg.psplit, cfg.claim_period) == (40, 0.5, 0.25, Config().claim_period)
    assert swarm_config(SimParams(), KinematicParams(seed_room=False)).claim_period is None
    assert swarm_config(SimParams(), KinematicParams()).msi is None
    for name, value in (("relay", False), ("detach_rate", 0.5), ("decompose_rate", 2.0),
                        ("embedding", "backtracking")):
        assert name in REFERENCE_ONLY
        with pytest.raises(ValueError, match=name):
            swarm_config(SimParams(), KinematicParams(**{name: value}))


def _experiment(tmp_path: Path, engine: str, kinematic: str) -> Path:
    p = tmp_path / f"e-{engine}.toml"
    p.write_text(f'[experiment]\nkind = "run"\n[input]\nfile = "{SNAKE}"\n[simulation]\nengine = "{engine}"\n'
                 f'modules = 5\ntrials = 1\nseed = 1\nmax_time = 30\n[kinematic]\n{kinematic}\n'
                 f'[output]\nresults = "r-{engine}.json"\n')
    return p


@pytest.mark.parametrize("key", REFERENCE_ONLY)
def test_a_python_world_parameter_with_the_firmware_engine_is_an_error(
        tmp_path: Path, key: str, capsys: pytest.CaptureFixture[str]) -> None:
    value = {"relay": "true", "embedding": '"auto"'}.get(key, "0.5")
    assert main(["run", str(_experiment(tmp_path, "kinematic", f"{key} = {value}")), "--out-dir", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert f"[kinematic] {key}" in err and "kinematic-reference" in err and "[bad-experiment]" in err
    assert main(["run", str(_experiment(tmp_path, "kinematic-reference", f"{key} = {value}")),
                 "--out-dir", str(tmp_path), "--progress", "never"]) == 0


def test_the_results_record_the_firmware_that_ran(tmp_path: Path) -> None:
    import hashlib

    out = tmp_path / "r.json"
    assert main(["simulate", SNAKE, "--engine", "kinematic", "--max-time", "20", "-o", str(out), "-q"]) == 0
    doc = json.loads(out.read_text())
    files = firmware_files(grammar("snake5"))
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    assert doc["reproduce"]["controller"] == {"decisions": "firmware", "firmware_sha256": h.hexdigest()}
    ref = tmp_path / "ref.json"
    assert main(["simulate", SNAKE, "--engine", "kinematic-reference", "--max-time", "20", "-o", str(ref), "-q"]) == 0
    assert "controller" not in json.loads(ref.read_text())["reproduce"]


@pytest.fixture
def own_folders():  # type: ignore[no-untyped-def]
    """--firmware installs a folder for the process: forget it after the test."""
    yield
    for rs in engine_mod.firmware_folders():
        engine_mod._built.pop(rs, None)
    engine_mod._folders.clear()


@pytest.mark.usefixtures("own_folders")
@pytest.mark.parametrize("jobs", ["1", "2"])
def test_simulate_runs_the_controller_of_a_firmware_folder(tmp_path: Path, jobs: str) -> None:
    """`ggc firmware` writes the folder a robot is flashed with; `--firmware` simulates exactly
    it: the same trials as the engine's own build, the folder's digest recorded, an edited
    source rebuilt and recorded as such."""
    import hashlib

    fw = tmp_path / "fw"
    assert main(["firmware", SNAKE, "-o", str(fw), "-q"]) == 0
    run = ["simulate", SNAKE, "--engine", "kinematic", "--modules", "6", "--trials", "2", "--seed", "4",
           "--max-time", "200", "--no-series", "-q", "--jobs", jobs]
    assert main([*run, "-o", str(tmp_path / "own.json")]) == 0
    assert main([*run, "--firmware", str(fw), "-o", str(tmp_path / "fw.json")]) == 0
    own, ran = (json.loads((tmp_path / f).read_text()) for f in ("own.json", "fw.json"))
    assert ran["trials"] == own["trials"]

    def digest() -> str:
        h = hashlib.sha256()
        for name in sorted(firmware_files(grammar("snake5"))):
            h.update(name.encode() + b"\0" + (fw / name).read_bytes() + b"\0")
        return h.hexdigest()

    assert ran["reproduce"]["controller"] == {"decisions": "firmware", "firmware_sha256": digest(),
                                              "folder": str(fw)}
    with (fw / "ggc_controller.c").open("a", encoding="utf-8") as f:
        f.write("/* flashed on 12 robots */\n")
    engine_mod._folders.clear()
    assert main([*run, "--firmware", str(fw), "-o", str(tmp_path / "edited.json")]) == 0
    edited = json.loads((tmp_path / "edited.json").read_text())
    assert edited["trials"] == own["trials"]
    assert edited["reproduce"]["controller"]["firmware_sha256"] == digest() != ran["reproduce"]["controller"][
        "firmware_sha256"]


@pytest.mark.usefixtures("own_folders")
def test_a_firmware_folder_of_another_rule_set_or_that_does_not_build_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    fw = tmp_path / "fw"
    assert main(["firmware", str(GRAMMARS / "star.gg"), "-o", str(fw), "-q"]) == 0
    out = tmp_path / "r.json"
    base = ["simulate", SNAKE, "--engine", "kinematic", "--max-time", "20", "-o", str(out), "-q"]
    assert main([*base, "--firmware", str(fw)]) == 1
    err = capsys.readouterr().err
    assert f"{fw}/firmware.json: error:" in err and "[firmware-mismatch]" in err and "'star'" in err
    assert main([*base, "--firmware", str(tmp_path / "none")]) == 1
    assert "no firmware.json" in capsys.readouterr().err
    odd = tmp_path / "odd"
    odd.mkdir()
    (odd / "firmware.json").write_text('{"states": [1, 2], "entries": 5}', encoding="utf-8")
    assert main([*base, "--firmware", str(odd)]) == 1
    err = capsys.readouterr().err
    assert "[firmware-mismatch]" in err and "internal error" not in err
    fw = tmp_path / "fw5"
    assert main(["firmware", SNAKE, "-o", str(fw), "-q"]) == 0
    with (fw / "ggc_controller.c").open("a", encoding="utf-8") as f:
        f.write("#error a robot builder's typo\n")
    assert main([*base, "--firmware", str(fw)]) == 1
    err = capsys.readouterr().err
    assert "[controller-build]" in err and "Traceback" not in err
    assert main(["simulate", SNAKE, "--engine", "kinematic-reference", "--firmware", str(fw)]) == 2
    assert not out.exists()


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_simulate_shows_the_progress_of_kinematic_trials_and_nothing_else_changes(
        tmp_path: Path, jobs: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import ggc.commands.progress

    monkeypatch.setattr(ggc.commands.progress, "LOG_INTERVAL", 0.0)
    outputs = {}
    for mode in ("always", "never"):
        out = tmp_path / f"{mode}.json"
        assert main(["simulate", SNAKE, "--engine", "kinematic", "--trials", "2", "--seed", "3", "--jobs", jobs,
                     "--max-time", "60", "--out", str(out), "-q", "--progress", mode]) == 0
        doc = json.loads(out.read_text())
        doc["reproduce"].pop("command")
        outputs[mode] = json.dumps(doc, sort_keys=True)
        lines = capsys.readouterr().err.splitlines()
        if mode == "never":
            assert lines == []
            continue
        assert lines[-1].startswith("ggc simulate: 100% 2/2") and "trial" in lines[-1], lines
        world = [x for x in lines if ": world time: " in x]
        # One job: each trial's world time (a line every 10 s of it); two: the trials as they finish.
        assert (len(world) >= 2 * 6) if jobs == "1" else (world == []), lines
    assert outputs["always"] == outputs["never"]


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_run_shows_the_progress_of_kinematic_trials_and_nothing_else_changes(
        tmp_path: Path, jobs: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import ggc.commands.progress

    monkeypatch.setattr(ggc.commands.progress, "LOG_INTERVAL", 0.0)
    exp = tmp_path / "k.toml"
    exp.write_text(f'[experiment]\nname = "k"\nkind = "run"\n[input]\nfile = "{SNAKE}"\n[simulation]\n'
                   'engine = "kinematic"\nmodules = 5\ntrials = 2\nseed = 3\nmax_time = 40\n'
                   '[output]\nresults = "k.json"\n')
    outputs = {}
    for mode in ("always", "never"):
        d = tmp_path / mode
        d.mkdir()
        assert main(["run", str(exp), "--out-dir", str(d), "--jobs", jobs, "--progress", mode]) == 0
        outputs[mode] = (d / "k.json").read_bytes()
        lines = capsys.readouterr().err.splitlines()
        if mode == "never":
            assert lines == []
            continue
        assert any(x.startswith("k: 100% 2/2") for x in lines), lines
        world = [x for x in lines if x.startswith("k: seed ") and ": world time: " in x]
        assert (len(world) >= 2 * 4) if jobs == "1" else (world == []), lines
    assert outputs["always"] == outputs["never"]


def test_a_kinematic_sweep_shows_each_trials_world_time(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    import ggc.commands.progress

    monkeypatch.setattr(ggc.commands.progress, "LOG_INTERVAL", 0.0)
    out = tmp_path / "s.csv"
    assert main(["sweep", SNAKE, "--engine", "kinematic", "--modules", "5,6", "--trials", "1",
                 "--max-time", "20", "--out", str(out), "--progress", "always"]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert any(x.startswith("ggc sweep: trial 2/2, seed 0: world time: 100%") for x in lines), lines
    assert any(x.startswith("ggc sweep: 100% 2/2") for x in lines), lines


@pytest.mark.usefixtures("own_folders")
def test_a_spawned_worker_gets_the_firmware_source_and_folders(tmp_path: Path) -> None:
    # Fork (Linux) inherits them; spawn (macOS, Windows) starts a fresh interpreter, which the
    # pool's initializer gives the source and the --firmware folders.
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from ggc.sim.results import Trial, run_trial, worker_setup

    init, initargs = worker_setup()
    assert initargs == (firmware_files, {})
    trial = Trial(grammar("snake5"), "kinematic", 5, SimParams(max_time=30.0), 1)
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=init,
                             initargs=initargs) as pool:
        assert pool.submit(run_trial, trial).result() == run_trial(trial)
    fw = tmp_path / "fw"
    assert main(["firmware", SNAKE, "-o", str(fw), "-q"]) == 0
    engine_mod.use_firmware_folder(grammar("snake5"), fw)
    init, initargs = worker_setup()
    assert initargs == (firmware_files, {grammar("snake5"): str(fw)})

    def digest() -> str:
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=init,
                                 initargs=initargs) as pool:
            return pool.submit(_firmware_digest, grammar("snake5")).result()

    assert digest() == firmware_controller(grammar("snake5")).sha256


def _firmware_digest(rs):  # type: ignore[no-untyped-def]
    """In a worker: the digest of the firmware its kinematic engine runs for ``rs``."""
    return firmware_controller(rs).sha256
