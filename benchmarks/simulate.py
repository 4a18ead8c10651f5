"""Benchmark of ggc's simulation engines, side by side in one run.

1. ``thesis`` engine, hexapod, N = 23, FRR 6: attempts per second, (a) over whole trials run to
   completion through the public API (per-trial overhead included) and (b) in one long run of the
   kernel; and the pure-Python kernel for reference.
2. ``ssa`` engine against BioNetGen's ``run_network`` SSA and gillespy2's SSACSolver on the same
   exported model (``ggc export --bngl``): events per second.

For (2) the model is the hexapod's rule set without its final, irreversible rule, so that no
run is absorbed at completion and every simulator runs the same CTMC for the same simulated
time. BNG prints its event count; gillespy2 does not, so its events/s uses the mean event count
of the other two simulators for the same time span (the same CTMC, so the same expectation).

Usage: python benchmarks/simulate.py [--repeats R] [--quick]
Needs ``pip install -e '.[bench]'`` for BioNetGen and gillespy2 (skipped when missing).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ggc.emit import bngl  # noqa: E402
from ggc.model.species import Network, counter_abstraction  # noqa: E402
from ggc.pipeline import compile_source  # noqa: E402
from ggc.rules.ir import RuleSet  # noqa: E402
from ggc.sim import SimParams, get_engine  # noqa: E402
from ggc.sim.kernel.native import load  # noqa: E402


def hexapod(frr: float = 6.0) -> RuleSet:
    return compile_source(str(ROOT / "grammars" / "hexapod.gg"), frr=frr).ruleset


def without_final(rs: RuleSet) -> RuleSet:
    return RuleSet(rs.target, tuple(r for r in rs.rules if not r.irreversible), rs.free_label, rs.frr,
                   rs.modules, rs.start, rs.meta)


def thesis_trials(rs: RuleSet, trials: int, python: bool = False) -> float:
    eng = get_engine("thesis")
    steps = 0
    t0 = time.perf_counter()
    for i in range(trials):
        steps += eng.run(rs, 23, SimParams(sample_cap=64, python_kernel=python), 1000 + i).steps
    return steps / (time.perf_counter() - t0)


def thesis_long(rs: RuleSet, frames: float, python: bool = False) -> float:
    eng = get_engine("thesis")
    t0 = time.perf_counter()
    r = eng.run(without_final(rs), 23, SimParams(max_time=frames, sample_cap=64, python_kernel=python), 7)
    return r.steps / (time.perf_counter() - t0)


def ssa_ggc(rs: RuleSet, t_end: float, seed: int) -> tuple[float, int, float]:
    """(wall seconds, events, CPU seconds)."""
    eng = get_engine("ssa")
    c0 = time.process_time()
    t0 = time.perf_counter()
    r = eng.run(rs, 23, SimParams(max_time=t_end, sample_cap=64), seed)
    return time.perf_counter() - t0, r.steps, time.process_time() - c0


def _bng_dir() -> Path | None:
    try:
        import bionetgen
    except ImportError:
        return None
    d = Path(bionetgen.__file__).parent / "bng-linux"
    return d if (d / "bin" / "run_network").exists() else None


def bng_network(bngl: str, work: Path) -> Path | None:
    """Generate the .net file once with BNG2.pl (not timed)."""
    d = _bng_dir()
    if d is None or shutil.which("perl") is None:
        return None
    model = work / "model.bngl"
    model.write_text(bngl.replace('simulate({method=>"ssa",t_end=>100,n_steps=>100})', ""))
    subprocess.run(["perl", str(d / "BNG2.pl"), model.name], cwd=work, capture_output=True, check=True)
    net = work / "model.net"
    return net if net.exists() else None


def ssa_bng(net: Path, t_end: float, seed: int) -> tuple[float, int, float, float]:
    """(wall seconds, events, BNG's own propagation CPU seconds, the process's CPU seconds)."""
    import resource

    d = _bng_dir()
    assert d is not None
    cmd = [str(d / "bin" / "run_network"), "-o", str(net.with_suffix("")) + "_run", "-p", "ssa", "-h", str(seed),
           "--cdat", "0", "--fdat", "0", str(net), str(t_end), "1"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    steps = int(re.search(r"TOTAL STEPS:\s*(\d+)", proc.stdout).group(1))  # type: ignore[union-attr]
    m = re.search(r"Propagation took\s*([0-9.eE+-]+)\s*CPU", proc.stdout)
    return wall, steps, float(m.group(1)) if m else float("nan"), cpu


def gillespy2_model(net: Network, rs: RuleSet, n: int) -> Any:
    import gillespy2

    weight = {r.id: float(r.weight) for r in rs.rules}
    model = gillespy2.Model(name="ggc")
    species = [gillespy2.Species(name=f"S{k}", initial_value=n if k == net.free else 0, mode="discrete")
               for k in range(len(net.species))]
    model.add_species(species)
    params = []
    reactions = []
    for i, rx in enumerate(net.reactions):
        p = gillespy2.Parameter(name=f"k{i}", expression=repr(weight[rx.rule_id] * rx.multiplicity))
        params.append(p)
        reac: dict[str, int] = {}
        for s in rx.reactants:
            reac[f"S{s}"] = reac.get(f"S{s}", 0) + 1
        prod: dict[str, int] = {}
        for s in rx.products:
            prod[f"S{s}"] = prod.get(f"S{s}", 0) + 1
        reactions.append(gillespy2.Reaction(name=f"R{i}", reactants=reac, products=prod, rate=p))
    model.add_parameter(params)
    model.add_reaction(reactions)
    return model


def ssa_gillespy2(model: Any, solver: Any, seed: int) -> float:
    t0 = time.perf_counter()
    model.run(solver=solver, seed=seed, number_of_trajectories=1)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="short runs (a smoke test, not a measurement)")
    args = ap.parse_args()
    reps = args.repeats
    quick = args.quick
    kernel = load()
    print(f"# ggc simulate benchmark; C kernel: {kernel.path if kernel else 'NOT AVAILABLE'}")
    print(f"# python {sys.version.split()[0]}, {os.cpu_count()} cpus, one core used")
    rs = hexapod(6.0)

    print("\n## thesis engine: hexapod, N = 23, FRR 6 (attempts/s; goal >= 5e6)")
    rows = []
    trials = 10 if quick else 60
    r1 = [thesis_trials(rs, trials) for _ in range(reps)]
    rows.append((f"C kernel, {trials} trials to completion (API)", r1))
    frames = 2e4 if quick else 4e5
    r2 = [thesis_long(rs, frames) for _ in range(reps)]
    rows.append((f"C kernel, one run of {frames:.0f} frames", r2))
    r3 = [thesis_long(rs, 200 if quick else 2000, python=True) for _ in range(max(1, reps // 2))]
    rows.append(("Python kernel (fallback)", r3))
    for name, xs in rows:
        print(f"{name:48s} median {statistics.median(xs):12.4g}   runs: " + " ".join(f"{x:.3g}" for x in xs))
    print(f"ratio C/Python: {statistics.median(r2) / statistics.median(r3):.1f}x; "
          f"goal ratio: {statistics.median(r2) / 5e6:.2f}x of 5e6")

    print("\n## ssa engine vs BioNetGen run_network vs gillespy2 SSACSolver (events/s)")
    model_rs = without_final(rs)
    net = counter_abstraction(model_rs, 23)
    print(f"model: hexapod without its final rule, N = 23: {len(net.species)} species, {len(net.reactions)} reactions")
    t_end = 2e4 if quick else 2e5
    ggc_runs = [ssa_ggc(model_rs, t_end, 100 + i) for i in range(reps)]
    ggc_rate = [ev / wall for wall, ev, _ in ggc_runs]
    ggc_cpu = [ev / cpu for _, ev, cpu in ggc_runs]
    ggc_events = statistics.mean(ev for _, ev, _ in ggc_runs)
    print(f"{'ggc ssa (C kernel), wall':48s} median {statistics.median(ggc_rate):12.4g} events/s   "
          f"events/run {ggc_events:.4g}  t_end {t_end:g}")
    print(f"{'ggc ssa (C kernel), CPU time':48s} median {statistics.median(ggc_cpu):12.4g} events/s")
    bng_rate: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        try:
            netfile = bng_network(bngl.convert(net), work)
        except subprocess.CalledProcessError as exc:
            netfile = None
            print(f"BioNetGen failed: {exc}")
        if netfile is None:
            print("BioNetGen: not installed (pip install -e '.[bench]')")
        else:
            runs = [ssa_bng(netfile, t_end, 100 + i) for i in range(reps)]
            bng_rate = [ev / wall for wall, ev, _, _ in runs]
            bng_proc = [ev / pc for _, ev, _, pc in runs if pc > 0]
            bng_prop = [ev / cpu for _, ev, cpu, _ in runs if cpu > 0]
            bng_events = statistics.mean(ev for _, ev, _, _ in runs)
            print(f"{'BioNetGen run_network SSA, wall':48s} median {statistics.median(bng_rate):12.4g} "
                  f"events/s   events/run {bng_events:.4g}")
            if bng_proc:
                print(f"{'BioNetGen run_network SSA, process CPU time':48s} median {statistics.median(bng_proc):12.4g} events/s")
            if bng_prop:
                print(f"{'BioNetGen, its own propagation CPU time':48s} median {statistics.median(bng_prop):12.4g} events/s")
            ggc_events = (ggc_events + bng_events) / 2
    try:
        import gillespy2
        import numpy as np

        model = gillespy2_model(net, model_rs, 23)
        model.timespan(np.array([0.0, t_end / 2, t_end]))
        solver = gillespy2.SSACSolver(model=model)
        ssa_gillespy2(model, solver, 1)  # the first run compiles the solver: not timed
        g_runs = [ssa_gillespy2(model, solver, 100 + i) for i in range(reps)]
        g_rate = [ggc_events / w for w in g_runs]
        print(f"{'gillespy2 SSACSolver (events estimated)':48s} median {statistics.median(g_rate):12.4g} events/s")
    except ImportError:
        print("gillespy2: not installed (pip install -e '.[bench]')")
    except Exception as exc:  # a benchmark reports what it could not measure
        print(f"gillespy2: failed: {type(exc).__name__}: {exc}")
    if bng_rate:
        print(f"ratio ggc ssa / BNG, wall: {statistics.median(ggc_rate) / statistics.median(bng_rate):.2f}x (goal >= 3x)")
        if bng_proc:
            print(f"ratio ggc ssa / BNG, CPU time: {statistics.median(ggc_cpu) / statistics.median(bng_proc):.2f}x")
        if bng_prop:
            print(f"ratio ggc ssa CPU / BNG propagation only: {statistics.median(ggc_cpu) / statistics.median(bng_prop):.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
