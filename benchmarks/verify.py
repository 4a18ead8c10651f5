"""Benchmark of ``ggc verify``: states, seconds, states/s and peak memory, side by side.

    python benchmarks/verify.py              # hexapod N = 23…26, random trees of 30, 40, 50 modules
    python benchmarks/verify.py --quick      # skip the 50-module trees
    python benchmarks/verify.py --seeds 1 2 3 --repeats 5
    python benchmarks/verify.py --proof 100 1000 10000 100000          # the proof for every N
    python benchmarks/verify.py --proof 100 1000 --baseline 855ef0e --explorer 100

Each case runs in a fresh interpreter, so its peak resident memory (ru_maxrss) is its own. The
time is the verification only (model, exploration and every property), not compiling or
starting Python; for cases under a second it is the median of ``--repeats`` runs. ``seconds``
is wall-clock time (states/s is computed from it), ``cpu s`` the process's CPU time, which
stays meaningful when other jobs share the cores. Random trees
come from a seeded generator: each new module docks at a uniformly chosen module that still
has a free port (at most 4), and the RSGP rule set is verified at N = |V|.

``--proof SIZES`` times the proof for every N instead (what ``ggc verify`` does without
``--modules``): per size a chain and a random tree per ``--seeds``, the whole process after
start-up — compiling the target, the closure, the proof, the text report — the median of
``--repeats`` runs (one run once a case takes more than 10 s), with the closure's types and
transitions and the verdict. ``--baseline GITREF`` runs the same cases with ggc as it was at
that commit (``git archive`` into a temporary directory, no worktree), row beside row, up to
``--baseline-max`` modules; ``--explorer SIZES`` adds the explicit explorer at N = |V| on
those sizes (``--explorer-states`` states at most). Each case runs in a fresh interpreter
under a 4 GB address-space limit (``ulimit -v``).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import resource
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def random_tree_source(n: int, seed: int) -> str:
    rng = random.Random(seed)
    deg = [0] * n
    lines = []
    for v in range(1, n):
        u = rng.choice([u for u in range(v) if deg[u] < 4])
        deg[u] += 1
        deg[v] += 1
        lines.append(f"    n{u} -- n{v}")
    return f"target random{n}s{seed} {{\n" + "\n".join(lines) + "\n}\n"


def run_case(kind: str, size: int, seed: int, modules: int, repeats: int) -> dict[str, object]:
    from ggc.model import ComponentTypes as Model
    from ggc.pipeline import compile_source, compile_text
    from ggc.verify.properties import verify_run

    if kind == "hexapod":
        rs = compile_source(os.path.join(ROOT, "grammars", "hexapod.gg")).ruleset
    else:
        rs = compile_text(random_tree_source(size, seed)).ruleset
    times = []
    cpu = []
    res = None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        res = verify_run(Model(rs), modules)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        if times[-1] > 1.0:
            break
    assert res is not None
    seconds = statistics.median(times)
    return {"case": kind if kind == "hexapod" else f"tree{size} seed {seed}", "modules": modules,
            "states": res.states, "transitions": res.transitions, "types": res.types,
            "seconds": seconds, "cpu_seconds": statistics.median(cpu), "runs": len(times), "verdicts": [f.verdict for f in res.findings],
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def chain_source(n: int) -> str:
    return f"target chain{n} {{\n" + "\n".join(f"    n{i} -- n{i + 1}" for i in range(n - 1)) + "\n}\n"


def run_proof(kind: str, size: int, seed: int, repeats: int) -> dict[str, object]:
    from ggc.emit import verify_text
    from ggc.pipeline import compile_text
    from ggc.verify.run import run

    walls, cpus = [], []
    rep = None
    text = chain_source(size) if kind == "chain" else random_tree_source(size, seed)
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        rs = compile_text(text).ruleset
        rep = run(rs)
        verify_text.convert(rep)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        if walls[-1] > 10.0:
            break
    assert rep is not None and rep.all_n is not None
    return {"case": f"{kind}{size}" + ("" if kind == "chain" else f" seed {seed}"), "modules": size,
            "types": rep.all_n.places, "transitions": rep.all_n.transitions,
            "seconds": statistics.median(walls), "cpu_seconds": statistics.median(cpus), "runs": len(walls),
            "verdict": rep.verdict, "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def run_explorer(kind: str, size: int, seed: int, max_states: int) -> dict[str, object]:
    from ggc.model import ComponentTypes
    from ggc.pipeline import compile_text
    from ggc.verify.properties import verify_run

    t0, c0 = time.perf_counter(), time.process_time()
    rs = compile_text(chain_source(size) if kind == "chain" else random_tree_source(size, seed)).ruleset
    res = verify_run(ComponentTypes(rs), size, max_states)
    verdict = "limit" if res.truncated else "fail" if res.failed else "pass"
    return {"case": "", "modules": size, "types": res.types, "transitions": res.transitions,
            "seconds": time.perf_counter() - t0, "cpu_seconds": time.process_time() - c0, "runs": 1,
            "verdict": f"{verdict} ({res.states:,} states)",
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def _case(args: list[str], pythonpath: str | None) -> dict[str, object] | None:
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = pythonpath
    # The proof of the baseline runs from its own copy of ggc, not this checkout.
    cmd = ["bash", "-c", 'ulimit -v 4000000 && exec "$@"', "case", sys.executable, __file__, *args]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=pythonpath or ROOT)
    if out.returncode != 0:
        return None
    row: dict[str, object] = json.loads(out.stdout)
    return row


def _baseline(ref: str) -> str:
    """A temporary directory holding ggc as it was at ``ref``."""
    where = tempfile.mkdtemp(prefix="ggc-baseline-")
    archive = subprocess.run(["git", "-C", ROOT, "archive", ref, "ggc"], check=True, capture_output=True).stdout
    with tempfile.TemporaryFile() as fh:
        fh.write(archive)
        fh.seek(0)
        with tarfile.open(fileobj=fh) as tar:
            tar.extractall(where, filter="data")
    return where


def proof_rows(sizes: list[int], seeds: list[int], repeats: int, baseline: str | None, baseline_max: int,
               explorer: list[int], explorer_states: int, rows_out: list[dict[str, object]]) -> None:
    print(f"{'case':<20}{'run':<10}{'types':>8}{'transitions':>13}{'seconds':>10}{'cpu s':>9}{'peak MB':>10}"
          f"  verdict")
    base = _baseline(baseline) if baseline is not None else None
    for size in sizes:
        for kind, seed in [("chain", 0)] + [("tree", s) for s in seeds]:
            runs: list[tuple[str, list[str], str | None]] = [
                ("ggc", ["--repeats", str(repeats), "--proof-case", kind, str(size), str(seed)], None)]
            if base is not None and size <= baseline_max:
                runs.append((f"{baseline}", ["--repeats", str(repeats), "--proof-case", kind, str(size),
                                             str(seed)], base))
            if size in explorer:
                runs.append(("explorer", ["--explorer-case", kind, str(size), str(seed), str(explorer_states)],
                             None))
            name = f"{kind}{size}" + ("" if kind == "chain" else f" seed {seed}")
            for label, args, path in runs:
                row = _case(args, path)
                if row is None:
                    print(f"{name:<20}{label:<10}{'':>8}{'':>13}{'':>10}{'':>9}{'':>10}  failed (limit or error)")
                    continue
                row["case"], row["run"] = name, label
                rows_out.append(row)
                print(f"{name:<20}{label:<10}{row['types']:>8,}{row['transitions']:>13,}{row['seconds']:>10.2f}"
                      f"{row['cpu_seconds']:>9.2f}{row['peak_mb']:>10.0f}  {row['verdict']}", flush=True)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="skip the 50-module trees")
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--json", metavar="OUT", help="also write the rows as JSON")
    p.add_argument("--proof", type=int, nargs="+", metavar="SIZE",
                   help="time the proof for every N on a chain and random trees of these sizes")
    p.add_argument("--case", nargs=4, metavar=("KIND", "SIZE", "SEED", "N"), help=argparse.SUPPRESS)
    p.add_argument("--baseline", metavar="GITREF", help="also time the proof of ggc at this commit")
    p.add_argument("--baseline-max", type=int, default=1000, metavar="SIZE",
                   help="the largest size the baseline runs (default 1000: it is quadratic)")
    p.add_argument("--explorer", type=int, nargs="+", default=[], metavar="SIZE",
                   help="also run the explicit explorer at N = |V| on these sizes")
    p.add_argument("--explorer-states", type=int, default=1_000_000)
    p.add_argument("--proof-case", nargs=3, metavar=("KIND", "SIZE", "SEED"), help=argparse.SUPPRESS)
    p.add_argument("--explorer-case", nargs=4, metavar=("KIND", "SIZE", "SEED", "STATES"), help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.proof_case:
        kind, size, seed = args.proof_case
        print(json.dumps(run_proof(kind, int(size), int(seed), args.repeats)))
        return 0
    if args.explorer_case:
        kind, size, seed, states = args.explorer_case
        print(json.dumps(run_explorer(kind, int(size), int(seed), int(states))))
        return 0
    if args.proof:
        proof: list[dict[str, object]] = []
        proof_rows(args.proof, args.seeds, args.repeats, args.baseline, args.baseline_max, args.explorer,
                   args.explorer_states, proof)
        if args.json:
            with open(args.json, "w", encoding="utf-8") as fh:
                json.dump(proof, fh, indent=2)
                fh.write("\n")
        return 0
    if args.case:
        kind, size, seed, n = args.case
        print(json.dumps(run_case(kind, int(size), int(seed), int(n), args.repeats)))
        return 0
    cases = [("hexapod", 23, 0, n) for n in range(23, 27)]
    for size in (30, 40) + (() if args.quick else (50,)):
        cases += [("tree", size, s, size) for s in args.seeds]
    rows = []
    print(f"{'case':<18}{'N':>4}{'states':>12}{'transitions':>14}{'seconds':>10}{'cpu s':>9}{'states/s':>12}"
          f"{'peak MB':>10}  verdicts")
    for kind, size, seed, n in cases:
        out = subprocess.run([sys.executable, __file__, "--repeats", str(args.repeats), "--case", kind,
                              str(size), str(seed), str(n)], check=True, capture_output=True, text=True)
        row = json.loads(out.stdout)
        rows.append(row)
        rate = row["states"] / row["seconds"]
        verdicts = "all pass" if set(row["verdicts"]) == {"pass"} else ",".join(row["verdicts"])
        print(f"{row['case']:<18}{row['modules']:>4}{row['states']:>12,}{row['transitions']:>14,}"
              f"{row['seconds']:>10.3f}{row['cpu_seconds']:>9.3f}{rate:>12,.0f}{row['peak_mb']:>10.0f}  {verdicts}",
              flush=True)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=2)
            fh.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
