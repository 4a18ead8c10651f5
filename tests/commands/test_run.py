"""``ggc run EXPERIMENT.toml``: the shipped experiment files, their checks, the reproducibility
record, and a sweep interrupted in a subprocess that resumes without losing or repeating trials."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ggc.commands.main import main
from ggc.experiments.files import read_experiment
from tests.conftest import GRAMMARS, default_sigint

ROOT = GRAMMARS.parent
SHIPPED = sorted((ROOT / "experiments").glob("*.toml"))


def test_the_shipped_experiment_files_read() -> None:
    assert len(SHIPPED) >= 8
    for path in SHIPPED:
        exp = read_experiment(str(path))
        assert exp.name == path.stem and Path(exp.input).exists()


def test_a_run_gives_the_trials_of_the_experiment_command(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    assert main(["run", str(ROOT / "experiments" / "fig5.2.toml"), "--out-dir", str(a)]) == 0
    assert "fig5.2: 1/1 trials completed" in capsys.readouterr().out
    assert main(["experiment", "fig5.2", "--out-dir", str(b)]) == 0
    ours, theirs = (json.loads((d / "fig5.2.json").read_text()) for d in (a, b))
    assert ours["trials"] == theirs["trials"] and ours["summary"] == theirs["summary"]
    rec = ours["reproduce"]
    assert rec["input"]["path"] == "../grammars/hexapod.gg" and len(rec["input"]["sha256"]) == 64
    assert rec["experiment"]["name"] == "fig5.2" and rec["versions"]["ggc"] and rec["versions"]["numpy"]
    assert (a / "fig5.2.png").read_bytes()[:4] == b"\x89PNG"


def _write(tmp_path: Path, body: str) -> Path:
    p = tmp_path / "e.toml"
    p.write_text(f'[input]\nfile = "{GRAMMARS / "snake5.gg"}"\n' + body, encoding="utf-8")
    return p


def test_the_kinematic_world_comes_from_the_file(tmp_path: Path) -> None:
    p = _write(tmp_path, '[experiment]\nkind = "run"\n[simulation]\nengine = "kinematic"\nmodules = 6\n'
                         'trials = 1\nseed = 2\nmax_time = 60\n[kinematic]\narena = 9.5\nwander_time = [2, 4]\n'
                         '[output]\nresults = "r.json"\n')
    assert main(["run", str(p), "--out-dir", str(tmp_path)]) == 0
    kin = json.loads((tmp_path / "r.json").read_text())["reproduce"]["kinematic"]
    assert kin["arena"] == 9.5 and kin["wander_time"] == [2, 4] and kin["speed"] == 1.0
    # The firmware world ran: the Python world's own fields (never read) are not recorded.
    assert not {"relay", "detach_rate", "decompose_rate", "embedding"} & set(kin)
    assert (kin["loss"], kin["latency"], kin["radio_range"]) == (0.0, 0.0, None)


def test_the_python_world_records_no_radio(tmp_path: Path) -> None:
    p = _write(tmp_path, '[experiment]\nkind = "run"\n[simulation]\nengine = "kinematic-reference"\nmodules = 6\n'
                         'trials = 1\nseed = 2\nmax_time = 20\n[output]\nresults = "r.json"\n')
    assert main(["run", str(p), "--out-dir", str(tmp_path)]) == 0
    kin = json.loads((tmp_path / "r.json").read_text())["reproduce"]["kinematic"]
    assert kin["relay"] is True and not {"loss", "latency", "radio_range"} & set(kin)


@pytest.mark.parametrize("body, message", [
    ('[experiment]\nkind = "walk"\n[output]\nresults = "r.json"\n', "kind is one of run, sweep"),
    ('[experiment]\nkind = "run"\n[simulation]\ntrails = 3\n[output]\nresults = "r.json"\n',
     "[simulation] has no field 'trails'"),
    ('[experiment]\nkind = "run"\n[simulation]\ntrials = "3"\n[output]\nresults = "r.json"\n',
     "trials must be int"),
    ('[experiment]\nkind = "run"\n[simulation]\nengine = "kinematic"\n[kinematic]\nspeeed = 2\n'
     '[output]\nresults = "r.json"\n', "[kinematic] has no field 'speeed'"),
    ('[experiment]\nkind = "run"\n[simulation]\nengine = "kinematic"\n[kinematic]\nspeed = -1\n'
     '[output]\nresults = "r.json"\n', "speed must be a positive number"),
    ('[experiment]\nkind = "sweep"\n[output]\nresults = "s.csv"\n', "needs a [grid] table"),
    ('[experiment]\nkind = "run"\n[output]\nresults = "r.json"\nplot = "r.jpg"\n', "a figure is .png"),
    ('[experiment\nkind = "run"\n', "not TOML"),
    ('[experiment]\nkind = "run"\n[simulation]\nmax_time = inf\n[output]\nresults = "r.json"\n',
     "max_time must be a positive finite number"),
    ('[experiment]\nkind = "run"\n[asa]\nmpp = 2.0\n[output]\nresults = "r.json"\n', "are probabilities"),
    ('[experiment]\nkind = "run"\n[output]\nresults = "r.json"\nplot = "r.png"\ndpi = 100000\n',
     "dpi is at most 1200"),
    ('[experiment]\nkind = "sweep"\n[grid]\nfrr = ' + str(list(range(1, 201))) + "\nmsi = "
     + str(list(range(1, 201))) + '\n[output]\nresults = "s.csv"\n', "[grid] has 40,000 points"),
    ('[experiment]\nkind = "sweep"\n[grid]\nmodules = [5.5]\n[output]\nresults = "s.csv"\n',
     "modules must be a list of integers"),
    ('[experiment]\nkind = "run"\n[analysis]\nmodules = 5\n[output]\nresults = "r.json"\n',
     '[analysis] is for kind = "analyze"'),
    ('[experiment]\nkind = "analyze"\n[simulation]\ntrials = 2\n[output]\nresults = "a.json"\n',
     '[simulation] is for kind = "run" or "sweep"'),
    ('[experiment]\nkind = "analyze"\n[output]\nresults = "a.json"\nplot = "a.png"\nfigure = "frr"\n',
     'figure "frr" needs [analysis] optimise = true or frr_range'),
    ('[experiment]\nkind = "analyze"\n[analysis]\nfrr_range = [5, 2]\n[output]\nresults = "a.json"\n',
     "frr_range is [A, B]"),
    ('[experiment]\nkind = "layout"\n[output]\nresults = "l.json"\nplot = "l.png"\n', "the layout is drawn as .svg"),
    ('[experiment]\nkind = "layout"\n[layout]\norient = { h = "E" }\n[output]\nresults = "l.json"\n',
     "orient needs rotate = true"),
    ('[experiment]\nkind = "run"\n[output]\nresults = "r.json"\nplot = "r.png"\nfigure = "frame"\n',
     'figure = "frame" is for a kinematic engine'),
    ('[experiment]\nkind = "run"\n[panels]\nmsi = [60]\nmpp = [1.0]\n[output]\nresults = "r.json"\n',
     "[panels] varies one of msi, mpp, psplit"),
    ('[experiment]\nkind = "run"\n[simulation]\nengine = "kinematic"\n[output]\nresults = "r.json"\n'
     'animate = "a.mp4"\n', "an animation is .html or .gif"),
    ('[experiment]\nkind = "run"\n[simulation]\nengine = "kinematic-ps"\n[kinematic]\nloss = 0.1\n'
     '[output]\nresults = "r.json"\n', "[kinematic] loss: the Python world of engine 'kinematic-ps' has no such"),
    ('[experiment]\nkind = "run"\n[simulation]\nengine = "kinematic"\n[kinematic]\nloss = 1.5\n'
     '[output]\nresults = "r.json"\n', "loss must be a probability"),
])
def test_a_bad_experiment_file_names_the_field(body: str, message: str, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(_write(tmp_path, body)), "--out-dir", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "[bad-experiment]" in err and message in err and "Traceback" not in err


SWEEP = """[experiment]
kind = "sweep"
[simulation]
engine = "thesis"
modules = 23
trials = 8
seed = 4
max_time = 30000
[grid]
frr = [4, 6, 8]
[output]
results = "s.csv"
"""


def _interrupted(exp: Path, cut: Path, journal: Path, sig: int) -> tuple[int, str]:
    """``ggc run EXP --out-dir CUT`` in a child process, sent ``sig`` once ``journal`` holds
    three finished trials: its exit status and stderr (skipped if it finishes first)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "ggc", "run", str(exp), "--out-dir", str(cut)],
                            stderr=subprocess.PIPE, text=True, env=env, preexec_fn=default_sigint)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if journal.exists() and len(journal.read_text().splitlines()) >= 1 + 3:
            break
        time.sleep(0.05)
    if proc.poll() is not None:
        pytest.skip("the run finished before it could be interrupted (a very fast machine)")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_sweep_resumes_without_losing_or_repeating_trials(sig: int, tmp_path: Path) -> None:
    exp = tmp_path / "e.toml"
    exp.write_text(f'[input]\nfile = "{GRAMMARS / "hexapod.gg"}"\n' + SWEEP, encoding="utf-8")
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    whole.mkdir()
    cut.mkdir()
    assert main(["run", str(exp), "--out-dir", str(whole)]) == 0
    journal = cut / "s.csv.partial"
    code, err = _interrupted(exp, cut, journal, sig)
    assert code in (130, 128 + signal.SIGTERM), err
    assert "with --resume" in err and not (cut / "s.csv").exists()
    kept = len(journal.read_text().splitlines()) - 1
    assert 3 <= kept < 24
    ran: list[int] = []
    import ggc.sim.sweep

    real = ggc.sim.sweep.run_trial

    def counting(trial: object) -> object:
        ran.append(1)
        return real(trial)  # type: ignore[arg-type]

    mp = pytest.MonkeyPatch()
    mp.setattr(ggc.sim.sweep, "run_trial", counting)
    try:
        assert main(["run", str(exp), "--out-dir", str(cut), "--resume"]) == 0
    finally:
        mp.undo()
    assert len(ran) == 24 - kept  # only the missing trials ran
    assert (cut / "s.csv").read_bytes() == (whole / "s.csv").read_bytes() and not journal.exists()


RUN = """[experiment]
kind = "run"
[simulation]
engine = "thesis"
modules = 23
trials = 24
seed = 4
max_time = 30000
sample_cap = 16
[output]
results = "r.json"
"""


def test_an_interrupted_run_resumes_without_losing_or_repeating_trials(tmp_path: Path) -> None:
    exp = tmp_path / "e.toml"
    exp.write_text(f'[input]\nfile = "{GRAMMARS / "hexapod.gg"}"\n' + RUN, encoding="utf-8")
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    whole.mkdir()
    cut.mkdir()
    assert main(["run", str(exp), "--out-dir", str(whole)]) == 0
    assert not (whole / "r.json.partial").exists()
    journal = cut / "r.json.partial"
    code, err = _interrupted(exp, cut, journal, signal.SIGINT)
    assert code == 130, err
    assert "with --resume to finish the run" in err and not (cut / "r.json").exists()
    kept = len(journal.read_text().splitlines()) - 1
    assert 3 <= kept < 24
    assert main(["run", str(exp), "--out-dir", str(cut)]) == 1  # not thrown away unasked
    ran: list[int] = []
    import ggc.sim.results

    real = ggc.sim.results.run_trial

    def counting(trial: object) -> object:
        ran.append(1)
        return real(trial)  # type: ignore[arg-type]

    mp = pytest.MonkeyPatch()
    mp.setattr(ggc.sim.results, "run_trial", counting)
    try:
        assert main(["run", str(exp), "--out-dir", str(cut), "--resume"]) == 0
    finally:
        mp.undo()
    assert len(ran) == 24 - kept  # only the missing trials ran
    assert (cut / "r.json").read_bytes() == (whole / "r.json").read_bytes() and not journal.exists()


def test_a_kinematic_trial_survives_the_journal() -> None:
    from ggc.experiments.files import _trial_from_journal
    from ggc.pipeline import compile_source
    from ggc.sim.params import SimParams
    from ggc.sim.results import Trial, run_trial

    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    from ggc.sim.kinematic.params import KinematicParams

    r = run_trial(Trial(rs, "kinematic", 6, SimParams(max_time=60.0, sample_cap=16), 2, KinematicParams()))
    again = _trial_from_journal(json.loads(json.dumps(r.to_json(True))))
    assert again.to_json(True) == r.to_json(True) and type(again) is type(r)


def test_an_analysis_and_a_layout_write_what_their_commands_write(tmp_path: Path) -> None:
    snake = str(GRAMMARS / "snake5.gg")
    p = _write(tmp_path, '[experiment]\nkind = "analyze"\n[analysis]\noptimise = true\n'
                         '[output]\nresults = "a.json"\nplot = "a.png"\n')
    assert main(["run", str(p), "--out-dir", str(tmp_path)]) == 0
    assert main(["analyze", snake, "--optimise", "frr", "--format", "json", "-o", str(tmp_path / "b.json"),
                 "--plot", str(tmp_path / "b.png")]) == 0
    ours, theirs = (json.loads((tmp_path / n).read_text()) for n in ("a.json", "b.json"))
    assert ours.pop("input") == str(GRAMMARS / "snake5.gg") and theirs.pop("input") == snake
    assert ours == theirs and (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    p = _write(tmp_path, '[experiment]\nkind = "layout"\n[output]\nresults = "l.json"\nplot = "l.svg"\n')
    assert main(["run", str(p), "--out-dir", str(tmp_path)]) == 0
    assert main(["layout", snake, "-o", str(tmp_path / "m.json"), "--draw", str(tmp_path / "m.svg"), "-q"]) == 0
    for a, b in (("l.json", "m.json"), ("l.svg", "m.svg")):
        assert (tmp_path / a).read_text() == (tmp_path / b).read_text()
