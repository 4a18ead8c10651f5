"""BNGL: the text of the species network, deterministic, and (slow tier, with the bench extra)
BioNetGen running it like the ssa engine."""

from __future__ import annotations

from pathlib import Path

import pytest

from ggc import __version__
from ggc.emit import bngl
from ggc.model.species import counter_abstraction
from ggc.rules.ir import RuleSet
from tests.sim.helpers import grammar


def test_the_snake_as_bngl() -> None:
    net = counter_abstraction(grammar("snake5", 3.0), 5)
    lines = bngl.convert(net, source="s.gg").splitlines()
    assert lines[:3] == [f"# Counter abstraction of 'snake5' written by ggc {__version__} from s.gg",
                         "# 5 species, 7 reactions, N = 5.", "begin model"]
    assert "  k1 3  # r1 [construct] A   A => h:1 - s1:1" in lines
    assert lines[lines.index("begin seed species") + 1] == "  S0() 5"
    assert "  Molecules Complete S4()" in lines
    assert "  R1: S0() + S0() -> S1() k1" in lines and "  R7: S3() -> S0() + S2() k7" in lines
    assert lines[-1] == 'simulate({method=>"ssa",t_end=>100,n_steps=>100})'
    bare = bngl.convert(net, t_end=2.5).splitlines()
    assert bare[0].endswith(f"ggc {__version__}") and bare[-1] == 'simulate({method=>"ssa",t_end=>2.5,n_steps=>100})'


def test_bngl_text_is_deterministic() -> None:
    rs = grammar("star")
    a = bngl.convert(counter_abstraction(rs, 9))
    b = bngl.convert(counter_abstraction(rs, 9))
    assert a == b
    assert a.count("->") == len(counter_abstraction(rs, 9).reactions)


@pytest.mark.slow
def test_bionetgen_runs_the_exported_model_like_the_ssa_engine(tmp_path: Path) -> None:
    # The same CTMC, so the same distribution of the number of events in [0, T]. The final rule
    # is left out so that no run is absorbed (BNG 2's run_network crashes when every propensity
    # is zero). Needs the bench extra; skipped without it.
    import math
    import re
    import shutil
    import statistics
    import subprocess

    bionetgen = pytest.importorskip("bionetgen")
    bng = Path(bionetgen.__file__).parent / "bng-linux"
    if not (bng / "bin" / "run_network").exists() or shutil.which("perl") is None:
        pytest.skip("BioNetGen binaries not available")
    from ggc.sim import SimParams, get_engine

    full = grammar("snake5", 3.0)
    rs = RuleSet(full.target, tuple(r for r in full.rules if not r.irreversible), full.free_label, full.frr)
    n, t_end = 6, 20.0
    model = tmp_path / "m.bngl"
    model.write_text(bngl.convert(counter_abstraction(rs, n)).replace(
        'simulate({method=>"ssa",t_end=>100,n_steps=>100})', ""))
    subprocess.run(["perl", str(bng / "BNG2.pl"), "m.bngl"], cwd=tmp_path, capture_output=True, check=True)
    assert "0.5*k1" in (tmp_path / "m.net").read_text()  # BNG's symmetry factor for S0 + S0
    theirs = []
    for seed in range(1, 401):
        out = subprocess.run([str(bng / "bin" / "run_network"), "-o", str(tmp_path / "run"), "-p", "ssa",
                              "-h", str(seed), "--cdat", "0", "--fdat", "0", str(tmp_path / "m.net"),
                              str(t_end), "1"], capture_output=True, text=True, check=True).stdout
        theirs.append(float(re.search(r"TOTAL STEPS:\s*(\d+)", out).group(1)))  # type: ignore[union-attr]
    ours = [float(get_engine("ssa").run(rs, n, SimParams(max_time=t_end, sample_cap=4), s).steps)
            for s in range(1, 2001)]
    se = math.sqrt(statistics.variance(theirs) / len(theirs) + statistics.variance(ours) / len(ours))
    assert abs(statistics.fmean(theirs) - statistics.fmean(ours)) < 4 * se, (statistics.fmean(theirs), statistics.fmean(ours))
