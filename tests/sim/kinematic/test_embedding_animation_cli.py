"""The kinematic engine's grid embeddings (ggc.layout's, checked for its needs), animation files
(of both worlds: the firmware world of ``kinematic`` and the Python one of ``kinematic-reference``)
and the ``--engine kinematic`` command line."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import pytest

from ggc.commands.main import main
from ggc.diagnostics import GgcError
from ggc.layout import Layout, problem_from_target, solve
from ggc.layout.search import backtracking_layout
from ggc.rules.ir import Target
from ggc.sim.engine import SimParams
from ggc.sim.kinematic.animation import record_trial, to_gif, to_html
from ggc.sim.kinematic.embedding import Embedding, embed, embed_backtracking, embedding_from_layout
from tests.sim.helpers import GRAMMARS, grammar

SNAKE = str(GRAMMARS / "snake5.gg")
ENGINES = ["kinematic", "kinematic-reference"]


@pytest.fixture(autouse=True)
def _firmware() -> None:
    from ggc.experiments.firmware import install

    install()


SHIPPED = ["snake5", "hexapod", "star", "comb", "deeptree"]


@pytest.mark.parametrize("name", SHIPPED)
def test_backtracking_embedding_is_ggc_layouts(name: str) -> None:
    t = grammar(name).target
    emb = embed_backtracking(t)
    layout = backtracking_layout(problem_from_target(t)).layout
    assert layout is not None
    assert emb == Embedding.of(layout, "backtracking") and len(set(emb.cells)) == t.size
    assert embed(t, use_layout=False) == emb


@pytest.mark.parametrize("name", SHIPPED)
def test_layout_embedding_is_the_solvers_first_layout(name: str) -> None:
    # ggc.layout is part of ggc: a failure there must show, not turn into a skip or a fallback.
    t = grammar(name).target
    emb = embedding_from_layout(t)
    assert emb is not None and emb.source == "layout"
    first = solve(problem_from_target(t), optimise_time=0.0)
    assert emb == Embedding.of(first, "layout") and embed(t) == emb


def test_layout_failures_are_not_hidden(monkeypatch: pytest.MonkeyPatch) -> None:
    import ggc.layout.solver

    t = grammar("snake5").target

    def crash(*args: object, **kwargs: object) -> Layout:
        raise ZeroDivisionError("a bug in the solver")

    monkeypatch.setattr(ggc.layout.solver, "solve", crash)
    with pytest.raises(ZeroDivisionError):
        embedding_from_layout(t)
    good = solve(problem_from_target(t), optimise_time=0.0)
    broken = dataclasses.replace(good, modules=(good.modules[1],) + good.modules[1:])
    monkeypatch.setattr(ggc.layout.solver, "solve", lambda *a, **k: broken)
    with pytest.raises(RuntimeError, match="invalid layout"):
        embedding_from_layout(t)


def test_hexapod_embedding_honours_ports() -> None:
    t = grammar("hexapod").target
    emb = embed_backtracking(t)
    b1, m1, l1 = emb.cell_of("b1"), emb.cell_of("m1"), emb.cell_of("l1_hip")
    assert (m1[0] - b1[0], m1[1] - b1[1]) == (1, 0)  # b1.E -- m1.W
    assert (l1[0] - b1[0], l1[1] - b1[1]) == (0, 1)  # b1.N -- l1.S


def test_no_embedding_is_reported() -> None:
    five = Target("star5", ("c", "a", "b", "d", "e", "f"),
                  (("c", "a"), ("c", "b"), ("c", "d"), ("c", "e"), ("c", "f")))
    with pytest.raises(GgcError, match="neighbours"):
        embed_backtracking(five)
    clash = Target("clash", ("u", "v", "w"), (("u", "v"), ("u", "w")), (("N", None), ("N", None)))
    with pytest.raises(GgcError, match="one port"):
        embed_backtracking(clash)
    facing = Target("facing", ("u", "v"), (("u", "v"),), (("N", "N"),))
    with pytest.raises(GgcError, match="face"):
        embed_backtracking(facing)
    apart = Target("apart", ("a", "b", "c", "d"), (("a", "b"), ("c", "d")))
    with pytest.raises(GgcError, match="not connected"):
        embed_backtracking(apart)
    # Four annotated turns to the left: e would land on a.
    loop = Target("loop", ("a", "b", "c", "d", "e"), (("a", "b"), ("b", "c"), ("c", "d"), ("d", "e")),
                  (("E", "W"), ("N", "S"), ("W", "E"), ("S", "N")))
    with pytest.raises(GgcError, match="no collision-free grid embedding exists") as exc:
        embed_backtracking(loop)
    assert exc.value.diagnostics[0].code == "no-embedding"
    with pytest.raises(GgcError, match="within 2 search steps"):
        embed_backtracking(grammar("snake5").target, limit=2)


@pytest.mark.parametrize("engine", ENGINES)
def test_html_is_self_contained_and_plays_the_trial(engine: str) -> None:
    res, rec = record_trial(grammar("snake5"), 5, SimParams(max_time=400.0), 4, engine=engine)
    page = to_html(rec)
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert not re.search(r"https?://|src=|href=|@import", page)
    data = json.loads(re.search(r'<script id="data" type="application/json">(.*?)</script>', page, re.S).group(1))  # type: ignore[union-attr]
    assert data["n"] == 5 and len(data["frames"]) == len(data["times"]) >= 2
    assert all(len(f) == 4 * 5 for f in data["frames"])
    assert data["times"][-1] == pytest.approx(res.end_time)
    # The firmware world's page carries every module's LED colour in every frame.
    if engine == "kinematic":
        assert len(data["leds"]) == len(data["frames"]) and all(len(f) == 5 for f in data["leds"])
    else:
        assert "leds" not in data


@pytest.mark.parametrize("engine", ENGINES)
def test_gif_is_readable(tmp_path: Path, engine: str) -> None:
    from PIL import Image

    _, rec = record_trial(grammar("snake5"), 5, SimParams(max_time=60.0), 4, cap=40, engine=engine)
    path = tmp_path / "a.gif"
    to_gif(rec, str(path), max_frames=12)
    with Image.open(path) as im:
        assert im.format == "GIF" and getattr(im, "n_frames", 1) >= 10


def test_cli_kinematic_with_animation(tmp_path: Path) -> None:
    out, page = tmp_path / "r.json", tmp_path / "a.html"
    assert main(["simulate", SNAKE, "--engine", "kinematic", "--seed", "4", "--modules", "5",
                 "--max-time", "300", "--animate", str(page), "-o", str(out), "-q"]) == 0
    doc = json.loads(out.read_text())
    assert doc["parameters"]["engine"] == "kinematic" and doc["parameters"]["time_unit"] == "seconds"
    assert "kinematic" in doc["trials"][0] and page.read_text().startswith("<!DOCTYPE html>")


@pytest.mark.parametrize("argv", [
    ["--animate", "a.html"],                          # not the kinematic engine
    ["--engine", "kinematic", "--animate", "a.mp4"],  # not a format we write
    ["--engine", "kinematic", "--animate", "nodir/a.gif"],
])
def test_animation_usage_errors(tmp_path: Path, argv: list[str], capsys: pytest.CaptureFixture[str],
                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", SNAKE, "--out", str(tmp_path / "r.json"), *argv]) == 2
    assert "[usage]" in capsys.readouterr().err


#: Runs the page's script under node with a stub DOM and canvas, 50 ms per animation frame.
_NODE_HARNESS = r"""const fs = require("fs");
const html = fs.readFileSync(process.argv[2], "utf8");
const data = html.match(/<script id="data" type="application\/json">([\s\S]*?)<\/script>/)[1];
const code = html.match(/<script>([\s\S]*?)<\/script>/)[1];
const ctx = new Proxy({}, { get: (t, k) => (k in t ? t[k] : () => {}), set: (t, k, v) => { t[k] = v; return true; } });
const els = {};
function el(id) {
  if (!els[id]) els[id] = { id, width: 640, height: 640, value: id === "speed" ? "20" : "0", textContent: "", innerHTML: "",
    getContext: () => ctx, set onclick(f) { this._click = f; }, set oninput(f) { this._input = f; } };
  if (id === "data") els[id].textContent = data;
  return els[id];
}
global.document = { getElementById: el };
let queue = [], now = 0;
global.requestAnimationFrame = (f) => queue.push(f);
new Function(code)();
for (let i = 0; i < 2000 && queue.length; i++) { const f = queue.shift(); now += 50; f(now); }
console.log(JSON.stringify({ last: el("t").textContent, seek: el("seek").value, max: el("seek").max, play: el("play").textContent }));
"""


@pytest.mark.parametrize("engine", ENGINES)
def test_html_page_plays_to_the_end(tmp_path: Path, engine: str) -> None:
    import shutil
    import subprocess

    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    res, rec = record_trial(grammar("snake5"), 5, SimParams(max_time=400.0), 4, cap=50, engine=engine)
    page = tmp_path / "a.html"
    page.write_text(to_html(rec))
    js = tmp_path / "run.js"
    js.write_text(_NODE_HARNESS)
    out = subprocess.run([node, str(js), str(page)], capture_output=True, text=True, timeout=60, check=True)
    state = json.loads(out.stdout)
    assert state["seek"] == state["max"] == len(rec.frames) - 1
    assert state["last"] == f"t = {res.end_time:.1f} s" and state["play"] == "play"
