"""Progress on stderr: a tqdm bar on a terminal, periodic lines off one, nothing with never,
and never in an output file."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from ggc.commands.main import main
from ggc.commands.progress import ProgressDisplay, ProgressLine
from tests.conftest import GRAMMARS

SNAKE = str(GRAMMARS / "snake5.gg")


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _run(line: ProgressLine, clock: Clock, total: int, step: float) -> None:
    for done in range(1, total + 1):
        clock.now += step
        line(done, total)


def test_off_a_terminal_a_line_is_written_every_interval_and_at_the_end() -> None:
    out, clock = io.StringIO(), Clock()
    _run(ProgressLine("ggc sweep", "auto", stream=out, interval=10.0, clock=clock), clock, 10, 4.0)
    lines = out.getvalue().splitlines()
    # Every 10 s (at 12, 24 and 36 s of 40), then the last one.
    assert len(lines) == 4
    assert lines[0].startswith("ggc sweep:  30% 3/10 [00:12<00:28")
    assert "4.00s/trial" in lines[0] and lines[-1].startswith("ggc sweep: 100% 10/10 [00:40<00:00")


def test_a_quick_stage_writes_nothing_in_a_log_unless_always() -> None:
    for mode, expected in (("auto", 0), ("never", 0), ("always", 1)):
        out, clock = io.StringIO(), Clock()
        _run(ProgressLine("x", mode, stream=out, interval=30.0, clock=clock), clock, 5, 1.0)
        assert len(out.getvalue().splitlines()) == expected, mode


def test_a_resumed_stage_counts_the_rate_of_this_run_only() -> None:
    out, clock = io.StringIO(), Clock()
    line = ProgressLine("x", "always", stream=out, interval=1000.0, clock=clock)
    for done in range(6, 11):  # 5 of 10 were done before
        clock.now += 1.0
        line(done, 10)
    assert "10/10" in out.getvalue() and "1.00trial/s" in out.getvalue()


def test_on_a_terminal_the_bar_is_tqdm_and_ends_its_line() -> None:
    term = Terminal()
    with ProgressDisplay("always", stream=term) as display:
        progress = display("ggc simulate")
        for done in range(1, 4):
            progress(done, 3)
    text = term.getvalue()
    assert "ggc simulate" in text and "3/3" in text and "\r" in text and text.endswith("\n")


def test_an_interrupted_stage_is_closed_by_the_display() -> None:
    out = io.StringIO()
    with pytest.raises(KeyboardInterrupt), ProgressDisplay("always", stream=out) as display:
        display("ggc sweep")(2, 10)
        raise KeyboardInterrupt
    assert out.getvalue().startswith("ggc sweep:  20% 2/10")


@pytest.mark.parametrize("mode", ["always", "never"])
def test_simulate_progress_goes_to_stderr_only(mode: str, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.json"
    assert main(["simulate", SNAKE, "--trials", "3", "--seed", "2", "--progress", mode, "-q",
                 "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert ("ggc simulate: 100% 3/3" in err) == (mode == "always")
    assert "ggc simulate" not in out.read_text() and json.loads(out.read_text())["trials"]


def test_sweep_reports_every_trial_as_it_finishes_with_two_jobs(tmp_path: Path) -> None:
    from ggc.pipeline import compile_source
    from ggc.sim.sweep import Grid, run_sweep

    seen: list[tuple[int, int]] = []
    rs = compile_source(SNAKE).ruleset
    run_sweep(rs, "thesis", Grid(frr=(2.0, 4.0), modules=(5,)), 3, 1, None, jobs=2,
              progress=lambda d, t: seen.append((d, t)))
    assert seen == [(d, 6) for d in range(1, 7)]


def test_analyze_reports_its_stages_in_a_log_and_nothing_else_changes(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import ggc.analyze.solve
    import ggc.commands.progress

    # A long run in little time: a line at every report, a report every 16 uniformisation steps.
    monkeypatch.setattr(ggc.commands.progress, "LOG_INTERVAL", 0.0)
    monkeypatch.setattr(ggc.analyze.solve, "CURVE_TICK", 16)
    outputs = {}
    for mode in ("always", "never"):
        report, plot = tmp_path / f"{mode}.json", tmp_path / f"{mode}.png"
        assert main(["analyze", SNAKE, "--optimise", "frr", "--format", "json", "-o", str(report),
                     "--plot", str(plot), "--progress", mode]) == 0
        outputs[mode] = (report.read_bytes(), plot.read_bytes())
        err = capsys.readouterr().err
        lines = err.splitlines()
        if mode == "never":
            assert err == ""
            continue
        scan = [x for x in lines if x.startswith("ggc analyze: FRR scan: ")]
        curve = [x for x in lines if x.startswith("ggc analyze: completion curve: ")]
        assert len(scan) >= 40 and scan[-1].startswith("ggc analyze: FRR scan: 100% 40/40") and "FRR/s" in scan[-1]
        assert len(curve) >= 5 and "100%" in curve[-1] and "step/s" in curve[-1]
        assert len(scan) + len(curve) == len(lines)
    assert outputs["always"] == outputs["never"]


def test_layout_reports_the_tightening_of_its_box_and_nothing_else_changes(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import ggc.commands.progress

    monkeypatch.setattr(ggc.commands.progress, "LOG_INTERVAL", 0.0)
    outputs = {}
    for mode in ("always", "never"):
        out, svg = tmp_path / f"{mode}.json", tmp_path / f"{mode}.svg"
        assert main(["layout", str(GRAMMARS / "hexapod.gg"), "-o", str(out), "--draw", str(svg), "-q",
                     "--progress", mode]) == 0
        outputs[mode] = (out.read_bytes(), svg.read_bytes())
        lines = capsys.readouterr().err.splitlines()
        if mode == "never":
            assert lines == []
            continue
        # The first layout's box, each probe's tightening, the tie-break: a line at each.
        assert lines and all(x.startswith("ggc layout: layout search: ") for x in lines), lines
        assert "100%" in lines[-1] and "bound/s" in lines[-1]
    assert outputs["always"] == outputs["never"]


def test_a_kinematic_trial_reports_its_world_time_and_nothing_else_changes(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import ggc.commands.progress

    monkeypatch.setattr(ggc.commands.progress, "LOG_INTERVAL", 0.0)
    outputs = {}
    for mode in ("always", "never"):
        out = tmp_path / f"{mode}.json"
        assert main(["simulate", SNAKE, "--engine", "kinematic", "--trials", "2", "--seed", "3",
                     "--max-time", "120", "--out", str(out), "-q", "--progress", mode]) == 0
        data = json.loads(out.read_text())
        data.pop("reproducibility", None)
        data.get("command", {}).pop("arguments", None)
        outputs[mode] = json.dumps(data["trials"], sort_keys=True)
        lines = capsys.readouterr().err.splitlines()
        if mode == "never":
            assert lines == []
            continue
        for seed in (3, 4):
            mine = [x for x in lines if x.startswith(f"ggc simulate: seed {seed}: world time: ")]
            # A line at every 10 s of world time, the last one at the horizon.
            assert len(mine) >= 2 and mine[-1].split(": ")[3].startswith("100% 120/120"), lines
        assert lines[-1].startswith("ggc simulate: 100% 2/2"), lines
    assert outputs["always"] == outputs["never"]
