"""Benchmark ``ggc analyze`` side by side with Storm on the same chain, in the same run.

    python benchmarks/analyze.py                 # hexapod N = 23…26, both semantics
    python benchmarks/analyze.py --large         # the verify benchmark's 40-module trees instead
    python benchmarks/analyze.py --repeats 5

For each case: ggc builds the chain and solves the expected time (``build_chain`` +
``expected_time``: the quantity Storm computes), and separately everything ``ggc analyze``
reports without the curve (``analyse``: mean, second moment, applications by kind; column
"all"); Storm parses the PRISM export, builds the model and checks ``R{"time"}=? [F "complete"]``,
with its default settings and (``--large``) also with its Eigen linear solver. Each measurement
runs in a fresh child process, so the peak resident memory (ru_maxrss) is per measurement; one
that takes longer than ``--timeout`` seconds is stopped and shown as "> T". Medians over
``--repeats``; the machine is shared, so compare the ratios, measured together.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import resource
import statistics
import sys
import tempfile
import time
from typing import Any

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)


def _ruleset(case: str) -> Any:
    from ggc.pipeline import compile_source, compile_text

    if case == "hexapod":
        return compile_source(os.path.join(ROOT, "grammars", "hexapod.gg"), frr=6).ruleset
    from verify import random_tree_source

    size, seed = (int(x) for x in case[len("tree"):].split("s"))
    return compile_text(random_tree_source(size, seed)).ruleset


def _ggc(case: str, n: int, semantics: str) -> dict[str, Any]:
    from ggc.analyze import analyse, build_chain
    from ggc.analyze.solve import expected_time

    rs = _ruleset(case)
    t0 = time.perf_counter()
    ch = build_chain(rs, n, semantics, 1_000_000)
    t1 = time.perf_counter()
    value = expected_time(ch, ch.weights(6))
    t2 = time.perf_counter()
    a = analyse(ch, 6)
    t3 = time.perf_counter()
    assert abs(a.expected - value) <= 1e-8 * value
    return {"states": ch.n_states, "value": value, "build": t1 - t0, "solve": t2 - t1,
            "total": t2 - t0, "all": t3 - t2, "solver": a.solver,
            "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def _storm(path: str, solver: str) -> dict[str, Any]:
    from ggc.analyze.storm import storm_check

    env = None
    if solver == "eigen":
        import stormpy.environments as E  # type: ignore[import-untyped]

        env = E.Environment()
        env.solver().set_linear_equation_solver_type(E.EquationSolverType.EIGEN)
    r = storm_check(path, 'R{"time"}=? [ F "complete" ]', precise=False, environment=env)
    return {"states": r.states, "value": r.value, "build": r.build_seconds, "solve": r.check_seconds,
            "total": r.build_seconds + r.check_seconds,
            "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def _child(timeout: float, fn: Any, *args: Any) -> dict[str, Any] | None:
    """``fn(*args)`` in a fresh process; None if it takes longer than ``timeout`` seconds."""
    pool = mp.get_context("spawn").Pool(1)
    try:
        out: dict[str, Any] = pool.apply_async(fn, args).get(timeout)
        return out
    except mp.TimeoutError:
        return None
    finally:
        pool.terminate()
        pool.join()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--large", action="store_true",
                   help="instead: the verify benchmark's 40-module trees, seeds 2, 3, 1 (1.4, 2.2, 3.1e5 states)")
    p.add_argument("--timeout", type=float, default=900.0, help="seconds per measurement (default 900)")
    p.add_argument("--frr-table", type=int, metavar="K",
                   help="instead: the optimal FRR for every grammar, N = |V| … |V|+K (docs/analyze.md)")
    args = p.parse_args()
    if args.frr_table is not None:
        return frr_table(args.frr_table)
    from ggc.analyze import build_chain
    from ggc.emit import prism

    if args.large:
        cases = [(f"tree40s{seed}", 40, "thesis") for seed in (2, 3, 1)]
        storms = ("default", "eigen")
    else:
        cases = [("hexapod", n, sem) for sem in ("thesis", "ctmc") for n in (23, 24, 25, 26)]
        storms = ("default",)
    print(f"{'case':<9} {'sem':<6} {'N':>3} {'states':>8}  {'ggc build':>9} {'solve':>7} {'total':>7} "
          f"{'MB':>5} {'all':>7}  " + "  ".join(f"{'Storm ' + st:>13} {'MB':>5} {'ggc/Storm':>9}"
                                                 for st in storms) + f"  {'rel. diff':>9}")
    tmp = tempfile.mkdtemp(prefix="ggc-bench-")
    for case, n, sem in cases:
        path = os.path.join(tmp, f"{case}-{n}-{sem}.prism")
        with open(path, "w") as fh:
            fh.write(prism.convert(build_chain(_ruleset(case), n, sem, 1_000_000), frr=6))
        ours = [r for r in (_child(args.timeout, _ggc, case, n, sem) for _ in range(args.repeats)) if r]
        if not ours:
            print(f"{case:<9} {sem:<6} {n:>3}  ggc: > {args.timeout:g} s", flush=True)
            continue

        def med(rows: list[dict[str, Any]], key: str) -> float:
            return statistics.median(r[key] for r in rows)

        line = (f"{case:<9} {sem:<6} {n:>3} {ours[0]['states']:>8,}  {med(ours, 'build'):>9.3f} "
                f"{med(ours, 'solve'):>7.3f} {med(ours, 'total'):>7.3f} {med(ours, 'rss_mb'):>5.0f} "
                f"{med(ours, 'all'):>7.3f}")
        diffs = []
        for st in storms:
            theirs = [r for r in (_child(args.timeout, _storm, path, st) for _ in range(args.repeats)) if r]
            if not theirs:
                line += f"  {'> ' + format(args.timeout, 'g'):>13} {'':>5} {'< ' + format(med(ours, 'total') / args.timeout, '.2f'):>9}"
                continue
            assert ours[0]["states"] == theirs[0]["states"], "ggc and Storm explored different chains"
            diffs.append(abs(ours[0]["value"] - theirs[0]["value"]) / abs(theirs[0]["value"]))
            line += (f"  {med(theirs, 'total'):>13.3f} {med(theirs, 'rss_mb'):>5.0f} "
                     f"{med(ours, 'total') / med(theirs, 'total'):>9.2f}")
        line += f"  {max(diffs):>9.2e}" if diffs else f"  {'':>9}"
        print(line + f"  ({ours[0]['solver']})", flush=True)
    return 0


def frr_table(k: int, max_states: int = 60_000) -> int:
    """The table of docs/analyze.md: optimal integer and real FRR (1..60) per grammar and N."""
    import glob

    from ggc.analyze import ChainTooLarge, build_chain
    from ggc.analyze.optimise import optimise_frr
    from ggc.analyze.solve import expected_time
    from ggc.pipeline import compile_source

    print("| grammar | |V| | N | semantics | states | best integer FRR | E at it | best real FRR | E at it | E at FRR 6 |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    only = os.environ.get("GGC_TABLE_ONLY")
    for path in sorted(glob.glob(os.path.join(ROOT, "grammars", "*.gg"))):
        if only and os.path.basename(path) not in only.split(","):
            continue
        # snakes.gg holds several targets; its smallest is the one an exact chain can hold
        rs = compile_source(path, target="snake10" if path.endswith("snakes.gg") else None).ruleset
        v = rs.target.size
        for sem in ("thesis", "ctmc"):
            for n in range(v, v + k + 1):
                name = os.path.basename(path)[:-3]
                try:
                    ch = build_chain(rs, n, sem, max_states)
                except ChainTooLarge:
                    print(f"| {name} | {v} | {n} | {sem} | > {max_states:,} | | | | | |", flush=True)
                    break
                opt = optimise_frr(ch, 1, 60)
                e6 = expected_time(ch, ch.weights(6))
                print(f"| {name} | {v} | {n} | {sem} | {ch.n_states:,} | {opt.integer} | {opt.integer_time:,.4g} "
                      f"| {opt.real:.3f} | {opt.real_time:,.4g} | {e6:,.4g} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
