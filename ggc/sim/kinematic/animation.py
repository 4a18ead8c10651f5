"""Animations of a kinematic trial: a self-contained HTML page (canvas + inline script, no
network) or a GIF (matplotlib + Pillow).

Modules are drawn as squares (turned by their heading while free), coloured by state: free
wandering, free stationary, approaching a port, sliding in, leaving; docked modules take their
structure's colour (a decomposing structure is drawn red) and docked pairs are joined by a line.
In the firmware world (engine ``kinematic``) a module is filled with the colour of its LED (the
controller's, by state label) and outlined in the colour of its mode as above; the lines are
its closed latches.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ggc.diagnostics import UsageError
from ggc.rules.ir import RuleSet
from ggc.sim.kinematic.controller import MODE_NAMES
from ggc.sim.kinematic.engine import KinematicTrialResult, firmware_controller, run_swarm, run_world
from ggc.sim.kinematic.params import FIRMWARE_ENGINES, KinematicParams
from ggc.sim.kinematic.state import APPROACH, BEHAVIOUR_NAMES, DOCKED, DOCKIN, LEAVE, W, X
from ggc.sim.kinematic.swarm import SwarmWorld
from ggc.sim.kinematic.world import World
from ggc.sim.params import SimParams

__all__ = ["Recording", "record_trial", "frame_cap", "MAX_POSES", "MIN_FRAMES", "write_animation",
           "check_animation_path", "to_html", "to_gif", "draw_frame", "STATE_COLOURS"]

#: Colours of the free behaviours (indexed as world.X, W, APPROACH, DOCKIN, LEAVE).
STATE_COLOURS = ("#9e9e9e", "#d0d0d0", "#ff9800", "#ffd54f", "#e53935")
STRUCTURE_COLOURS = ("#3949ab", "#00897b", "#8e24aa", "#43a047", "#1e88e5", "#6d4c41", "#c0ca33",
                     "#5e35b1", "#00acc1", "#f4511e")
DECOMPOSING = "#b71c1c"


@dataclass(slots=True)
class Recording:
    """Frames of a trial: per frame the time, per module (x, y, heading, colour index) and the
    docked pairs. Colour indices 0-4 are free states, 5+ structures, -1 decomposing. A recording
    of the firmware world also keeps every module's LED colour (0xRRGGBB) per frame."""

    side: float
    n: int
    every: int = 1
    cap: int = 600
    times: list[float] = field(default_factory=list)
    frames: list[list[float]] = field(default_factory=list)
    edges: list[list[int]] = field(default_factory=list)
    title: str = ""
    leds: list[list[int]] = field(default_factory=list)

    def __call__(self, w: World | SwarmWorld) -> None:
        if w.steps % self.every:
            return
        if len(self.times) >= self.cap:
            del self.times[1::2]
            del self.frames[1::2]
            del self.edges[1::2]
            del self.leds[1::2]
            self.every *= 2
            if w.steps % self.every:
                return
        self.capture(w)

    def capture(self, w: World | SwarmWorld) -> None:
        """Record the world now (whatever the spacing)."""
        if isinstance(w, SwarmWorld):
            self._capture_swarm(w)
            return
        colour = np.where(w.sid >= 0, DOCKED, w.beh).astype(np.int64)
        for s in w.structures.values():
            colour[s.members] = -1 if s.decomposing else 5 + s.sid % len(STRUCTURE_COLOURS)
        # Python's round of each float (correctly rounded, unlike numpy's), whole columns at once.
        xs = [round(v, 3) for v in w.pos[:, 0].tolist()]
        ys = [round(v, 3) for v in w.pos[:, 1].tolist()]
        ts = [round(v, 3) for v in np.where(w.sid < 0, w.th, math.pi / 2).tolist()]
        row: list[float] = [v for quad in zip(xs, ys, ts, colour.tolist()) for v in quad]
        e: list[int] = []
        for s in w.structures.values():
            for a, b in sorted(s.edges):
                e.extend((a, b))
        self.times.append(round(w.time, 3))
        self.frames.append(row)
        self.edges.append(e)

    def _capture_swarm(self, w: SwarmWorld) -> None:
        latched = (w.link >= 0).any(axis=1)
        colour = _MODE_COLOUR[w.mode]
        colour = np.where(w.box & (colour == APPROACH), DOCKIN, colour)
        for members in w.structures():
            # A structure keeps its colour as it grows: it is named by its smallest module.
            m = np.asarray(members, dtype=np.int64)
            colour[m] = np.where(w.mode[m] == _DECOMPOSING, -1, 5 + members[0] % len(STRUCTURE_COLOURS))
        xs = [round(v, 3) for v in w.pos[:, 0].tolist()]
        ys = [round(v, 3) for v in w.pos[:, 1].tolist()]
        ts = [round(v, 3) for v in np.where(latched, math.pi / 2, w.th).tolist()]
        self.times.append(round(w.time, 3))
        self.frames.append([v for quad in zip(xs, ys, ts, colour.tolist()) for v in quad])
        i, p = np.nonzero(w.link >= 0)
        j = w.link[i, p]
        keep = i < j
        self.edges.append([v for ab in zip(i[keep].tolist(), j[keep].tolist()) for v in ab])
        self.leds.append([int(v) & 0xFFFFFF for v in w.hal_out["led"].tolist()])


#: The colour index of each controller mode (MODE_NAMES): wandering, stationary, approaching,
#: docked (replaced by its structure's), decomposing (replaced by -1 inside a structure), leaving.
_MODE_COLOUR = np.array([W, X, APPROACH, DOCKED, DOCKED, LEAVE], dtype=np.int64)
_DECOMPOSING = MODE_NAMES.index("decomposing")


#: A recording keeps at most this many module poses in all (fewer, further apart frames for
#: large swarms: a page of 10^4 modules stays about 25 MB), but no fewer than MIN_FRAMES frames.
MAX_POSES = 1_000_000
MIN_FRAMES = 30


def frame_cap(cap: int, n: int) -> int:
    """The frames a recording of ``n`` modules keeps: ``cap``, fewer (down to MIN_FRAMES) when
    that many frames would hold more than MAX_POSES poses."""
    return min(cap, max(MIN_FRAMES, MAX_POSES // max(n, 1)))


def record_trial(rs: RuleSet, n: int, params: SimParams, seed: int, cap: int = 600,
                 kparams: KinematicParams | None = None,
                 engine: str = "kinematic") -> tuple[KinematicTrialResult, Recording]:
    """Re-run one trial of ``engine`` (identical to the unrecorded run) and keep at most ``cap``
    frames."""
    kp = kparams if kparams is not None else KinematicParams()
    rec = Recording(side=kp.arena_side(n), n=n, cap=frame_cap(cap, n))
    w: World | SwarmWorld
    if engine in FIRMWARE_ENGINES:
        res, w = run_swarm(rs, n, params, seed, firmware_controller(rs).controller, kp, on_step=rec)
    else:
        res, w = run_world(rs, n, params, seed, kp, on_step=rec)
    if not rec.times or rec.times[-1] < round(w.time, 3):
        rec.capture(w)  # the final state (the completed target) is always the last frame
    outcome = f"completed at {res.time:g} s" if res.completed else f"not completed by {res.end_time:g} s"
    rec.title = f"{rs.target.name}: {n} modules, seed {seed}, {outcome}"
    return res, rec


def _legend(leds: bool = False) -> list[tuple[str, str]]:
    names = [BEHAVIOUR_NAMES[k] for k in range(5)]
    out = [(STATE_COLOURS[k], names[k]) for k in range(5)] + [(STRUCTURE_COLOURS[0], "docked"),
                                                             (DECOMPOSING, "decomposing")]
    if leds:
        return [(c, f"{name} (outline)") for c, name in out] + [("#ffffff", "fill: the module's LED")]
    return out


def to_html(rec: Recording) -> str:
    """A self-contained page that plays the recording (no external resources)."""
    data: dict[str, Any] = {
        "side": rec.side, "n": rec.n, "times": rec.times, "frames": rec.frames, "edges": rec.edges,
        "free": list(STATE_COLOURS), "structures": list(STRUCTURE_COLOURS), "decomposing": DECOMPOSING,
        "title": rec.title, "legend": _legend(bool(rec.leds))}
    if rec.leds:
        data["leds"] = rec.leds
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    title = rec.title.replace("&", "&amp;").replace("<", "&lt;")
    return _HTML.replace("__TITLE__", title).replace("__DATA__", payload)


_HTML = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>__TITLE__</title>
<style>body{font-family:sans-serif;margin:1em}canvas{border:1px solid #444;background:#fafafa}
#bar{margin:.5em 0}span.k{display:inline-block;width:1em;height:1em;margin:0 .3em 0 1em;vertical-align:middle}</style>
</head><body>
<h3>__TITLE__</h3>
<canvas id="c" width="640" height="640"></canvas>
<div id="bar"><button id="play">pause</button>
<input id="seek" type="range" min="0" value="0" style="width:420px">
<select id="speed"><option value="1">1x</option><option value="2" selected>2x</option><option value="5">5x</option><option value="20">20x</option></select>
<span id="t"></span></div><div id="legend"></div>
<script id="data" type="application/json">__DATA__</script>
<script>
"use strict";
const D = JSON.parse(document.getElementById("data").textContent);
const cv = document.getElementById("c"), g = cv.getContext("2d");
const seek = document.getElementById("seek"), tl = document.getElementById("t");
const S = cv.width / D.side;
seek.max = D.frames.length - 1;
let k = 0, playing = true, acc = 0, last = null;
document.getElementById("legend").innerHTML = D.legend.map(
  ([c, n]) => '<span class="k" style="background:' + c + '"></span>' + n).join("");
function colour(c) { return c < 0 ? D.decomposing : c < 5 ? D.free[c] : D.structures[c - 5]; }
function draw() {
  const f = D.frames[k], e = D.edges[k];
  g.clearRect(0, 0, cv.width, cv.height);
  g.lineWidth = 3; g.strokeStyle = "#222";
  for (let i = 0; i < e.length; i += 2) {
    const a = e[i] * 4, b = e[i + 1] * 4;
    g.beginPath(); g.moveTo(f[a] * S, cv.height - f[a + 1] * S);
    g.lineTo(f[b] * S, cv.height - f[b + 1] * S); g.stroke();
  }
  g.lineWidth = 1;
  for (let i = 0; i < D.n; i++) {
    const x = f[4 * i] * S, y = cv.height - f[4 * i + 1] * S, th = f[4 * i + 2], c = f[4 * i + 3];
    g.save(); g.translate(x, y); g.rotate(-th);
    if (D.leds) { g.fillStyle = "#" + (0x1000000 + D.leds[k][i]).toString(16).slice(1); g.strokeStyle = colour(c); g.lineWidth = 0.12 * S; }
    else { g.fillStyle = colour(c); g.strokeStyle = "#333"; g.lineWidth = 1; }
    g.fillRect(-0.45 * S, -0.45 * S, 0.9 * S, 0.9 * S); g.strokeRect(-0.45 * S, -0.45 * S, 0.9 * S, 0.9 * S);
    if (c < 5) { g.beginPath(); g.moveTo(0.1 * S, -0.2 * S); g.lineTo(0.45 * S, 0); g.lineTo(0.1 * S, 0.2 * S); g.fillStyle = "#333"; g.fill(); }
    g.restore();
  }
  tl.textContent = "t = " + D.times[k].toFixed(1) + " s";
  seek.value = k;
}
function tick(ts) {
  // 20 frames a second at 1x; the recording is evenly spaced in simulated time.
  if (last !== null && playing) {
    acc += (ts - last) / 50 * Number(document.getElementById("speed").value);
    const steps = Math.floor(acc); acc -= steps;
    k = Math.min(D.frames.length - 1, k + steps);
    if (k >= D.frames.length - 1) { playing = false; document.getElementById("play").textContent = "play"; }
    draw();
  }
  last = ts; requestAnimationFrame(tick);
}
document.getElementById("play").onclick = function () {
  if (!playing && k >= D.frames.length - 1) { k = 0; }
  playing = !playing; this.textContent = playing ? "pause" : "play";
};
seek.oninput = function () { k = Number(seek.value); playing = false;
  document.getElementById("play").textContent = "play"; draw(); };
draw(); requestAnimationFrame(tick);
</script></body></html>
"""


def draw_frame(ax: Any, rec: Recording, k: int) -> None:
    """Draw frame ``k`` of ``rec`` on matplotlib axes ``ax``: all modules as one collection of
    squares and all docked pairs as one collection of lines (two artists, whatever the number of
    modules: one artist per module took seconds a frame at 10^4 modules)."""
    from matplotlib.collections import LineCollection, PolyCollection

    ax.clear()
    ax.set_xlim(0, rec.side)
    ax.set_ylim(0, rec.side)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    f = np.array(rec.frames[k]).reshape(-1, 4)
    e = np.array(rec.edges[k], dtype=np.int64).reshape(-1, 2)
    if len(e):
        ax.add_collection(LineCollection(list(f[e][:, :, :2]), colors="#222", linewidths=1.5, zorder=3))
    # Each square's corners turned about its centre by heading - 90 degrees.
    a = f[:, 2] - math.pi / 2
    c, s = np.cos(a), np.sin(a)
    corners = np.array([[-0.45, -0.45], [0.45, -0.45], [0.45, 0.45], [-0.45, 0.45]])
    verts = f[:, None, :2] + np.stack([corners[None, :, 0] * c[:, None] - corners[None, :, 1] * s[:, None],
                                       corners[None, :, 0] * s[:, None] + corners[None, :, 1] * c[:, None]], axis=2)
    palette = np.array([*STATE_COLOURS, *STRUCTURE_COLOURS, DECOMPOSING])
    modes = palette[np.where(f[:, 3] < 0, len(palette) - 1, f[:, 3]).astype(np.int64)]
    if rec.leds:
        leds = [f"#{v:06x}" for v in rec.leds[k]]
        ax.add_collection(PolyCollection(verts, facecolors=leds, edgecolors=modes, linewidths=1.6, zorder=2))
    else:
        ax.add_collection(PolyCollection(verts, facecolors=modes, edgecolors="#333", linewidths=0.5, zorder=2))
    ax.set_title(f"{rec.title}\nt = {rec.times[k]:.0f} s", fontsize=7)


def to_gif(rec: Recording, path: str, max_frames: int = 150, fps: int = 10) -> None:
    """Write the recording as a GIF (at most ``max_frames`` frames, evenly spread)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import PillowWriter

    picks = np.unique(np.linspace(0, len(rec.frames) - 1, min(max_frames, len(rec.frames))).round().astype(int))
    fig, ax = plt.subplots(figsize=(3.6, 3.9), dpi=72)
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, path, dpi=72):
        for k in picks:
            draw_frame(ax, rec, int(k))
            writer.grab_frame()
    plt.close(fig)


def check_animation_path(path: str) -> None:
    """UsageError unless ``path`` ends in .html or .gif and its directory exists."""
    low = path.lower()
    if not (low.endswith(".html") or low.endswith(".gif")):
        raise UsageError(f"--animate {path}: animations are written as .html or .gif")
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise UsageError(f"--animate {path}: no such directory '{d}'")


def write_animation(path: str, rs: RuleSet, n: int, params: SimParams, seed: int,
                    kparams: KinematicParams | None = None, engine: str = "kinematic") -> KinematicTrialResult:
    """``--animate``: re-run trial ``seed`` of ``engine`` and write ``path`` (.html or .gif)."""
    check_animation_path(path)
    low = path.lower()
    res, rec = record_trial(rs, n, params, seed, cap=600 if low.endswith(".html") else 300, kparams=kparams,
                            engine=engine)
    if low.endswith(".html"):
        from ggc.output import write_output

        write_output(path, to_html(rec))
    else:
        to_gif(rec, path)
    return res


def recording_json(rec: Recording) -> dict[str, Any]:
    return {"side": rec.side, "n": rec.n, "times": rec.times, "frames": rec.frames, "edges": rec.edges}
