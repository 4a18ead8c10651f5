"""``python -m tests.hostile [--write] [--jobs J] [WORD …]``: run the hostile-input suite (or the
cases whose name contains one of the words), print every case that did not end acceptably, the
table, and the slowest cases and largest memory; ``--write`` puts the table in docs/hostile.md."""

from __future__ import annotations

import argparse
import sys
import time

from tests.hostile.cases import all_cases
from tests.hostile.runner import MEMORY_BOUND, TIME_BOUND, run
from tests.hostile.table import table, write


def main() -> int:
    p = argparse.ArgumentParser(prog="python -m tests.hostile")
    p.add_argument("words", nargs="*")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--write", action="store_true", help="update the table in docs/hostile.md")
    args = p.parse_args()
    cases = [c for c in all_cases() if not args.words or any(w in c.ident for w in args.words)]
    t0 = time.monotonic()
    outcomes = list(run(cases, args.jobs))
    for o in outcomes:
        if not o.ok:
            print(f"{o.kind}: {o.case.ident} (exit {o.status}, {o.seconds:.1f} s)\n  "
                  + "\n  ".join(o.stderr.strip().splitlines()[-4:]))
    print(table(outcomes))
    slow = sorted(outcomes, key=lambda o: -o.seconds)[:5]
    print(f"{len(outcomes)} cases in {time.monotonic() - t0:.0f} s; bounds: {TIME_BOUND:.0f} s, "
          f"{MEMORY_BOUND / 2**30:.0f} GiB of address space")
    print("slowest: " + "; ".join(f"{o.case.ident} {o.seconds:.1f} s" for o in slow))
    big = max(outcomes, key=lambda o: o.peak_rss)
    print(f"largest peak resident size: {big.case.ident} {big.peak_rss / 2**20:.0f} MiB")
    if args.write and not args.words:
        write(outcomes)
    return 0 if all(o.ok for o in outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
