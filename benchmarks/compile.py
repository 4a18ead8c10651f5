"""Compile speed and memory: parse + compile + write rules.json for random trees.

    python benchmarks/compile.py [--sizes 1000 10000 100000] [--repeat 3] [--general-parser]

Each measurement runs in a fresh process (so peak memory is that run's own); the figures are
medians over the repeats, with the stage split (parse, lower, RSGP, write). Goal:
10^5 modules in under 2 s and 500 MB on a 2-core machine. Figures are recorded in
docs/performance.md.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

_WORKER = r"""
import json, resource, sys, time
import gc; gc.disable()  # as ggc.commands.main.main does
t0 = time.perf_counter()
from ggc.dsl.parser import parse_text
from ggc.inputs import read_source
from ggc.dsl.lower import lower, select_target
from ggc.compile.rsgp import compile_tree
from ggc.emit.rules_json import chunks
from ggc.output import write_output
from ggc.dsl.parser import _parser
_parser(sys.argv[3] == "fast")  # building the LALR tables: a fixed start-up cost, reported apart
t1 = time.perf_counter()
src = read_source(sys.argv[1])
f = parse_text(src.text, sys.argv[1], simple_chains=sys.argv[3] == "fast")
t2 = time.perf_counter()
tree = lower(f, select_target(f, None))
t3 = time.perf_counter()
rs = compile_tree(tree)
t4 = time.perf_counter()
write_output(sys.argv[2], chunks(rs, source=sys.argv[1]))
t5 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "parse": t2 - t1, "lower": t3 - t2, "rsgp": t4 - t3,
                  "write": t5 - t4, "total": t5 - t1, "rules": len(rs.rules),
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10_000, 100_000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", help="also write the results here")
    ap.add_argument("--general-parser", action="store_true",
                    help="also time parsing without the one-token fast path for plain chains")
    args = ap.parse_args()

    from ggc.randtree import random_tree, tree_to_gg

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.sizes:
            _, edges = random_tree(n, seed=n)
            path = os.path.join(tmp, f"tree{n}.gg")
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(tree_to_gg(f"tree{n}", edges))
            variants = ["fast", "general"] if args.general_parser else ["fast"]
            meds = {}
            for variant in variants:
                runs = []
                for _ in range(args.repeat):
                    out = subprocess.run([sys.executable, "-c", _WORKER, path, os.path.join(tmp, "r.json"),
                                          variant], check=True, capture_output=True, text=True)
                    runs.append(json.loads(out.stdout))
                meds[variant] = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
            med = meds["fast"]
            if "general" in meds:
                med["parse_general"] = meds["general"]["parse"]
            med["modules"] = n
            med["file_kb"] = os.path.getsize(path) / 1024
            med["json_mb"] = os.path.getsize(os.path.join(tmp, "r.json")) / 2**20
            rows.append(med)

    head = f"{'modules':>8} {'rules':>7} {'parse s':>8} {'lower s':>8} {'rsgp s':>8} {'write s':>8} " \
           f"{'total s':>8} {'s/1k mod':>9} {'peak MB':>8} {'json MB':>8}"
    print(f"median of {args.repeat} runs each, fresh process per run; start-up (imports, LALR tables) "
          f"excluded from total: median {statistics.median(r['import'] for r in rows):.3f} s")
    print(head)
    for r in rows:
        print(f"{r['modules']:>8} {int(r['rules']):>7} {r['parse']:>8.3f} {r['lower']:>8.3f} "
              f"{r['rsgp']:>8.3f} {r['write']:>8.3f} {r['total']:>8.3f} "
              f"{1000 * r['total'] / r['modules']:>9.4f} {r['peak_mb']:>8.0f} {r['json_mb']:>8.1f}")
    if args.general_parser:
        print("\nparsing, one-token plain chains (default) vs element by element, same files:")
        for r in rows:
            print(f"{r['modules']:>8} modules: {r['parse']:.3f} s vs {r['parse_general']:.3f} s "
                  f"(x{r['parse_general'] / r['parse']:.2f})")
    if len(rows) > 1:
        first, last = rows[0], rows[-1]
        ratio = (last["total"] / last["modules"]) / (first["total"] / first["modules"])
        print(f"time per module, {last['modules']} vs {first['modules']} modules: x{ratio:.2f} "
              "(1.0 = perfectly linear)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
