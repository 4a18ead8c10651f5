"""Ctrl-C while z3 searches: z3 takes the signal itself and answers "unknown"; ggc must still end
as interrupted (130) and write nothing, not write the layout it had as if all went well."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ggc.randtree import tree_to_gg
from tests.conftest import default_sigint
from tests.layout.helpers import grid_grown_tree


@pytest.mark.slow
def test_ctrl_c_during_the_layout_search_writes_nothing(tmp_path: Path) -> None:
    _, edges = grid_grown_tree(150, 1)  # z3 needs tens of seconds here
    src = tmp_path / "big.gg"
    src.write_text(tree_to_gg("big", edges), encoding="utf-8")
    out = tmp_path / "big.json"
    proc = subprocess.Popen([sys.executable, "-m", "ggc", "layout", str(src), "-o", str(out),
                             "--timeout", "0"], cwd=tmp_path, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)
    time.sleep(6.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "ggc: interrupted" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.gg"]
