"""Layout speed: z3 grid layout of the grammars and of random trees, and firmware table sizes.

    python benchmarks/layout.py [--repeat 3] [--sizes 25 50 100 200] [--timeout 30] [--json OUT]

Two families of random trees, side by side:

* ``randtree``: ggc.randtree.random_tree (each module joins a uniformly chosen earlier one with
  a free port). These are bushy; from about 20 modules on most have no layout at all, which the
  packing check proves before z3 runs.
* ``grid-grown``: trees grown cell by cell on the grid (each new module on a free cell next to a
  random placed one), so a layout exists by construction; z3 has to find one.

Figures are medians over ``--repeat`` runs (each in this process, fresh z3 context): ``first``,
the time to the first layout or refusal (``solve(..., optimise_time=0)``: depth-first search,
then z3), ``z3-only`` the same with the search off (``search=False``), and ``total``, a separate
full run with the bounding-box tightening (capped at ``--optimise-time``). A case that hits
``--timeout`` is run once. The results go into docs/layout.md.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ggc.emit.firmware import build_tables  # noqa: E402
from ggc.layout.model import Annotation, LayoutProblem, problem_from_target  # noqa: E402
from ggc.layout.solver import LayoutError, solve  # noqa: E402
from ggc.pipeline import compile_source  # noqa: E402
from ggc.randtree import random_tree  # noqa: E402

STEPS = ((0, 1), (1, 0), (0, -1), (-1, 0))


def grid_grown(n: int, seed: int) -> list[tuple[int, int]]:
    rng = random.Random(seed)
    cells = {(0, 0)}
    pos = [(0, 0)]
    edges = []
    while len(pos) < n:
        i = rng.randrange(len(pos))
        dx, dy = rng.choice(STEPS)
        c = (pos[i][0] + dx, pos[i][1] + dy)
        if c not in cells:
            cells.add(c)
            edges.append((i, len(pos)))
            pos.append(c)
    return edges


def problem_of(n: int, edges: list[tuple[int, int]]) -> LayoutProblem:
    notes: tuple[Annotation, ...] = ()
    return LayoutProblem(f"t{n}", tuple(f"m{i}" for i in range(n)), tuple(edges), notes)


def _outcome(err: LayoutError) -> str:
    if err.timed_out:
        return "time-out"
    if err.witness is not None:
        return "refuted (packing)"
    return f"refuted ({err.diagnostics[0].code})"


def measure(p: LayoutProblem, timeout: float, optimise: float) -> dict[str, object]:
    """One run of each: first layout (default: search then z3), first layout (z3 alone), full."""
    out: dict[str, object] = {}
    for key, search in (("first", True), ("z3", False)):
        t0 = time.perf_counter()
        try:
            first = solve(p, timeout=timeout, optimise_time=0, search=search)
            out[key + "_outcome"] = "layout"
            out[key + "_box"] = f"{first.width}x{first.height}"
        except LayoutError as err:
            out[key + "_outcome"] = _outcome(err)
        out[key] = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        full = solve(p, timeout=timeout, optimise_time=optimise)
        out["box"] = f"{out['first_box']} -> {full.width}x{full.height}{'' if full.optimal else ' (not proved)'}"
    except LayoutError as err:
        out["box"] = ""
        out["first_outcome"] = _outcome(err)
    out["total"] = time.perf_counter() - t0
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[25, 50, 100, 200])
    ap.add_argument("--seeds", type=int, default=3, help="random trees per size and family")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--optimise-time", type=float, default=10.0)
    ap.add_argument("--json", help="also write the results here")
    args = ap.parse_args()
    rows = []

    def run(label: str, p: LayoutProblem) -> None:
        ms = [measure(p, args.timeout, args.optimise_time)]
        # A case that hit the time limit would only measure the limit again.
        if "time-out" not in (ms[0]["first_outcome"], ms[0]["z3_outcome"]):
            ms += [measure(p, args.timeout, args.optimise_time) for _ in range(args.repeat - 1)]

        def med(key: str) -> float:
            return statistics.median(float(m[key]) for m in ms)  # type: ignore[arg-type]

        row = {"case": label, "modules": p.size, "outcome": ms[0]["first_outcome"],
               "z3_outcome": ms[0]["z3_outcome"], "box": ms[0]["box"], "runs": len(ms),
               "first_s": med("first"), "z3_first_s": med("z3"), "total_s": med("total")}
        rows.append(row)
        z3_note = "" if row["z3_outcome"] == row["outcome"] else f" (z3 alone: {row['z3_outcome']})"
        print(f"{label:<24} {p.size:>5} {row['first_s']:>9.3f} {row['z3_first_s']:>9.3f} "
              f"{row['total_s']:>9.3f}  {str(row['outcome']) + z3_note:<32} {row['box']}", flush=True)

    print(f"{'case':<24} {'mods':>5} {'first s':>9} {'z3-only':>9} {'total s':>9}  {'outcome':<32} "
          "box (first -> tightened)")
    for g in sorted((ROOT / "grammars").glob("*.gg")):
        if g.name == "snakes.gg":
            continue
        run(g.stem, problem_from_target(compile_source(str(g)).ruleset.target))
    run("snake100", problem_from_target(compile_source(str(ROOT / "grammars" / "snakes.gg"),
                                                       target="snake100").ruleset.target))
    for n in args.sizes:
        for seed in range(args.seeds):
            names, edges = random_tree(n, seed)
            index = {x: i for i, x in enumerate(names)}
            run(f"randtree n={n} s={seed}", problem_of(n, [(index[u], index[v]) for u, v in edges]))
        for seed in range(args.seeds):
            run(f"grid-grown n={n} s={seed}", problem_of(n, grid_grown(n, seed)))
    print()
    print(f"{'grammar':<12} {'states':>6} {'rules':>6} {'entries':>7} {'table bytes':>11}")
    sizes = []
    for g in sorted((ROOT / "grammars").glob("*.gg")):
        if g.name == "snakes.gg":
            continue
        c = compile_source(str(g))
        t = build_tables(c.ruleset, None)
        sizes.append({"grammar": g.stem, "states": len(t.labels), "rules": t.n_rules,
                      "entries": len(t.entries), "bytes": t.table_bytes})
        print(f"{g.stem:<12} {len(t.labels):>6} {t.n_rules:>6} {len(t.entries):>7} {t.table_bytes:>11}")
    if args.json:
        Path(args.json).write_text(json.dumps({"layout": rows, "firmware": sizes}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
