"""Steps per second of the two kinematic worlds, side by side, at 10^2 ... 10^5 modules.

    python benchmarks/kinematic.py [--modules 100,1000,10000,100000] [--repeats R]
                                   [--grammar hexapod] [--radio-range R] [--profile]

``World`` is the engine whose decisions are Python (ASA on, MSI 60 s); ``SwarmWorld`` runs the
grammar's compiled controller (``ggc firmware``'s files built with the system C compiler) for
every module in one call per step, with its invariant checks on (``check="raise"``) and off;
``swarm-python`` is the same world with its per-step work in its Python methods (``native`` None)
rather than in the native world (``ggc/sim/kinematic/_world.c``), checks on. ``--radio-range``
bounds the firmware world's broadcasts (default: the whole arena, whose copies grow with n²).
Each case runs in a fresh process (so that its peak RSS is its own) R times: a warm-up of W
steps (so that seeds, structures and docking attempts are under way), then S timed steps; the
steps, warm-ups and repeats shrink at the big sizes (see ``_plan``). Reported: the median
steps/s by wall clock and by CPU time (``time.process_time``, less noisy on a loaded machine),
the median ×real time at dt 0.1 s, and the process's peak RSS. ``--profile`` prints the top
functions of one timed run of each case (cProfile, own time); ``--parts`` the CPU time per step
of each part of the firmware worlds' step (``SwarmWorld.step``'s calls, timed one by one in
one run after the warm-up: the timing adds a few µs per part).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
ENGINES = ("world", "swarm-python", "swarm", "swarm-nocheck")
#: The parts of SwarmWorld.step that --parts times (the controller's step as "controller").
PARTS = ("_fill_inputs", "controller", "_check_applications", "_connectors", "_post_messages", "_drive_commands",
         "_move", "_check_world")


def _plan(n: int, steps: int, warmup: int, repeats: int) -> tuple[int, int, int]:
    """(steps, warm-up, repeats) for n modules: fewer at the big sizes."""
    if n >= 100_000:
        return max(3, steps // 40), max(10, warmup // 20), 1
    if n >= 10_000:
        return max(10, steps // 10), max(30, warmup // 4), min(repeats, 2)
    return steps, warmup, repeats


def _controller(grammar: str) -> Any:
    from ggc.emit import firmware
    from ggc.layout import problem_from_target, solve
    from ggc.pipeline import compile_source
    from ggc.sim.kinematic.controller import load_controller

    rs = compile_source(str(ROOT / "grammars" / f"{grammar}.gg")).ruleset
    files = firmware.convert(firmware.build_tables(rs, solve(problem_from_target(rs.target)), f"{grammar}.gg"))
    folder = Path(tempfile.mkdtemp(prefix="ggc-bench-fw-"))
    for name, text in files.items():
        (folder / name).write_text(text, encoding="utf-8")
    return load_controller(folder)


def _world(engine: str, grammar: str, n: int, seed: int, radio_range: float | None = None) -> Any:
    from ggc.sim.engine import ASAParams
    from ggc.sim.kinematic import KinematicParams, World

    if engine == "world":
        from ggc.pipeline import compile_source

        rs = compile_source(str(ROOT / "grammars" / f"{grammar}.gg")).ruleset
        return World(rs, n, KinematicParams(), seed, ASAParams(msi=60.0))
    from ggc.sim.kinematic.controller import Config
    from ggc.sim.kinematic.swarm import SwarmWorld

    w = SwarmWorld(_controller(grammar), n, KinematicParams(), seed, Config(msi=60.0),
                   check="off" if engine == "swarm-nocheck" else "raise", radio_range=radio_range)
    if engine == "swarm-python":
        w.native = None
    return w


def parts(w: Any, steps: int) -> dict[str, float]:
    """CPU µs per step of each of PARTS over ``steps`` steps of the SwarmWorld ``w`` (its
    methods wrapped in this instance only), and "step": the whole step."""
    spent = dict.fromkeys(PARTS, 0.0)

    def timed(name: str, f: Any) -> Any:
        def call(*args: Any) -> Any:
            t = time.process_time()
            try:
                return f(*args)
            finally:
                spent[name] += time.process_time() - t
        return call

    for name in PARTS:
        if name != "controller":
            setattr(w, name, timed(name, getattr(w, name)))
    ctl = w.ctl
    w.ctl = type("Timed", (), {"step_all": staticmethod(timed("controller", ctl.step_all))})()
    t0 = time.process_time()
    for _ in range(steps):
        w.step()
    total = time.process_time() - t0
    w.ctl = ctl
    for name in PARTS:
        w.__dict__.pop(name, None)
    return {"step": total / steps * 1e6, **{k: v / steps * 1e6 for k, v in spent.items()}}


def run_case(engine: str, grammar: str, n: int, steps: int, warmup: int, repeats: int,
             profile: bool, radio_range: float | None = None, timing: bool = False) -> dict[str, Any]:
    """One case in this process: medians over ``repeats`` seeds (and with ``timing``, the parts
    of one more run of the first seed's world)."""
    wall, cpu = [], []
    split: dict[str, float] = {}
    largest = 0
    top = ""
    for r in range(repeats):
        w = _world(engine, grammar, n, 1 + r, radio_range)
        for _ in range(warmup):
            w.step()
        prof = cProfile.Profile() if profile and r == 0 else None
        if prof is not None:
            prof.enable()
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            w.step()
        wall.append(steps / (time.perf_counter() - t0))
        cpu.append(steps / max(time.process_time() - c0, 1e-9))
        if prof is not None:
            prof.disable()
            out = tempfile.TemporaryFile("w+")
            pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(12)
            out.seek(0)
            top = out.read()
        largest = max(largest, int(w.largest()))
        if timing and r == 0 and engine != "world":
            split = parts(w, steps)
    return {"parts": split if timing and engine != "world" else {},"engine": engine, "n": n, "steps": steps, "warmup": warmup, "repeats": repeats,
            "wall": statistics.median(wall), "cpu": statistics.median(cpu), "largest": largest,
            "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, "profile": top}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--warmup", type=int, default=600)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--grammar", default="hexapod")
    ap.add_argument("--modules", default="100,1000,10000,100000")
    ap.add_argument("--engines", default=",".join(ENGINES))
    ap.add_argument("--radio-range", type=float, default=None)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--parts", action="store_true", help="the CPU time of each part of the firmware worlds' step")
    ap.add_argument("--case", help=argparse.SUPPRESS)  # one case, run in a child process
    args = ap.parse_args(argv)
    if args.case:
        engine, n, steps, warmup, repeats = args.case.split(":")
        print(json.dumps(run_case(engine, args.grammar, int(n), int(steps), int(warmup), int(repeats),
                                  args.profile, args.radio_range, args.parts)))
        return 0
    load = os.getloadavg()
    radio = "whole arena" if args.radio_range is None else f"{args.radio_range:g}"
    print(f"kinematic worlds, {args.grammar}, radio range {radio}, dt 0.1 s, load {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"{'engine':>14} {'modules':>8} {'steps':>6} {'warm':>5} {'reps':>4} {'steps/s':>9} "
          f"{'cpu st/s':>9} {'x real':>8} {'largest':>7} {'peak MB':>8}")
    for n in (int(x) for x in args.modules.split(",")):
        steps, warmup, repeats = _plan(n, args.steps, args.warmup, args.repeats)
        for engine in args.engines.split(","):
            cmd = [sys.executable, __file__, "--grammar", args.grammar,
                   "--case", f"{engine}:{n}:{steps}:{warmup}:{repeats}"]
            if args.profile:
                cmd.append("--profile")
            if args.parts:
                cmd.append("--parts")
            if args.radio_range is not None:
                cmd += ["--radio-range", str(args.radio_range)]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                print(f"{engine:>14} {n:>8} failed: {proc.stderr.strip().splitlines()[-1:]}")
                continue
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            print(f"{engine:>14} {n:>8} {steps:>6} {warmup:>5} {repeats:>4} {r['wall']:>9.1f} {r['cpu']:>9.1f} "
                  f"{r['wall'] * 0.1:>8.2f} {r['largest']:>7} {r['rss_mb']:>8.0f}")
            if args.profile:
                print(r["profile"])
            if r["parts"]:
                print(" " * 15 + "µs/step: " + ", ".join(f"{k.lstrip('_')} {v:.0f}" for k, v in r["parts"].items()))
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
