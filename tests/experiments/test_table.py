"""The table of the thesis's experiments."""

from __future__ import annotations

import subprocess
import sys

NAMES = ["fig5.2", "fig5.3", "fig5.4", "fig5.5", "fig5.5-ssa", "fig5.6", "fig5.7",
         "ps5.8", "ps5.9", "ps5.10", "kin-hexapod23", "kin-hexapod115"]


def test_the_table_lists_every_experiment_and_importing_one_registers_nothing() -> None:
    # A fresh interpreter: the kinematic experiments, imported first, leave the table's module
    # unimported (they used to add themselves to it on import).
    code = (
        "import sys\n"
        "import ggc.experiments.kinematic\n"
        "assert 'ggc.experiments.thesis' not in sys.modules\n"
        "from ggc.experiments.thesis import EXPERIMENTS\n"
        "assert all(e.claim and callable(e.run) for e in EXPERIMENTS.values())\n"
        "print(' '.join(EXPERIMENTS))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == NAMES
