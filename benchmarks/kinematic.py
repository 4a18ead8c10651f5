"""Steps per second of the kinematic engine for 10, 100 and 1,000 modules (one core).

    python benchmarks/kinematic.py [--steps S] [--repeats R] [--grammar hexapod]

Each case runs R times for S time steps, after a warm-up of W steps (default 600 = 60 s of
simulated time, so that seeds, structures and docking attempts are under way), with ASA on
(MSI 60 s), and reports the median steps/s. The module count is the
environment's N; the target is the grammar's (hexapod: 23 modules, so at 100 and 1,000 there
are several hexapods' worth of modules assembling in parallel).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from ggc.pipeline import compile_source
from ggc.sim.engine import ASAParams
from ggc.sim.kinematic import KinematicParams, World


def bench(grammar: str, n: int, steps: int, repeats: int, warmup: int, seed: int = 1) -> tuple[float, dict[str, float]]:
    rs = compile_source(str(Path(__file__).resolve().parents[1] / "grammars" / f"{grammar}.gg")).ruleset
    rates = []
    info: dict[str, float] = {}
    for r in range(repeats):
        w = World(rs, n, KinematicParams(), seed + r, ASAParams(msi=60.0))
        for _ in range(warmup):
            w.step()
        t0 = time.perf_counter()
        for _ in range(steps):
            w.step()
        rates.append(steps / (time.perf_counter() - t0))
        info = {"arena": w.side, "largest": w.largest(), "structures": len(w.structures)}
    return statistics.median(rates), info


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--warmup", type=int, default=600)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--grammar", default="hexapod")
    ap.add_argument("--modules", default="10,100,1000")
    args = ap.parse_args(argv)
    print(f"kinematic engine, {args.grammar}, {args.steps} steps after {args.warmup} x {args.repeats} "
          f"(median), dt 0.1 s")
    print(f"{'modules':>8} {'arena':>7} {'structures':>10} {'steps/s':>10} {'x real time':>12}")
    for n in (int(x) for x in args.modules.split(",")):
        rate, info = bench(args.grammar, n, args.steps, args.repeats, args.warmup)
        print(f"{n:>8} {info['arena']:>7.0f} {info['structures']:>10.0f} {rate:>10.1f} {rate * 0.1:>12.1f}")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
