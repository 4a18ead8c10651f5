"""``ggc export --bngl`` run by BioNetGen (BNG2.pl from the bionetgen wheel) as written, for every
target of grammars/: the site graph with BioNetGen's SSA (network generated from the rules) and
with the network-free NFsim, and the counter abstraction with the SSA; each run reaches a
complete target. In the slow tier, the mean completion time of both simulators is ggc's exact
one (``ggc analyze --semantics ctmc``), a statistical test."""

from __future__ import annotations

import math
import shutil
import statistics
import subprocess
import sys
from pathlib import Path

import pytest

from ggc.analyze import analyse
from ggc.commands.main import main
from ggc.model.chain import build_chain
from ggc.pipeline import compile_source
from tests.conftest import GRAMMARS
from tests.optional.exports import CASES, case_id

bionetgen = pytest.importorskip("bionetgen", reason="BioNetGen with NFsim: pip install 'ggc-robotics[tools]'")

BNG2 = Path(bionetgen.__file__).parent / ("bng-mac" if sys.platform == "darwin" else "bng-linux") / "BNG2.pl"
#: What BioNetGen and NFsim say about every model of this shape: BNG rewrites its own .net file
#: around a run; NFsim warns that it counts species only with complex bookkeeping (which
#: BNG2.pl turns on), that a binding rule joins two molecules of one type (there is one), and
#: how it labels large complexes.
KNOWN = ("writeFile(): Overwriting existing file", "Creating a Species Observable",
         "allows a moleculeType to bind another of the same type",
         "Species with more than 20 molecules will be labeled with the Quasi method")


def _bng(model: Path) -> str:
    """BNG2.pl on ``model`` in its folder; its output, with no warning but the known ones."""
    if shutil.which("perl") is None:
        pytest.skip("BNG2.pl needs perl")
    proc = subprocess.run(["perl", str(BNG2), model.name], cwd=model.parent, capture_output=True, text=True)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    notices = [line for line in out.splitlines() if "warn" in line.lower() or "error" in line.lower()]
    assert all(any(k in line for k in KNOWN) for line in notices), notices
    return out


def _rows(gdat: Path) -> list[list[float]]:
    head, *rows = gdat.read_text().splitlines()
    assert head.split()[1:] == ["time", "Free", "Complete"], head
    return [[float(x) for x in row.split()] for row in rows if row.strip()]


def _first_completion(gdat: Path) -> float:
    """The first output time at which a complete target exists (inf if none)."""
    return next((t for t, _free, complete in _rows(gdat) if complete >= 1), math.inf)


@pytest.mark.parametrize(("variant", "options"), [("ssa", []), ("nf", ["--method", "nf"]),
                                                  ("counters", ["--counters"])])
@pytest.mark.parametrize(("path", "target"), CASES, ids=case_id)
def test_bionetgen_runs_the_export_as_written(tmp_path: Path, path: Path, target: str, variant: str,
                                              options: list[str]) -> None:
    model = tmp_path / "m.bngl"
    assert main(["export", "--bngl", str(path), "--target", target, "-o", str(model), *options]) == 0
    _bng(model)
    gdat = tmp_path / ("m.gdat" if variant != "counters" else "m.gdat")
    rows = _rows(gdat)
    assert math.isfinite(_first_completion(gdat))
    if variant != "nf":  # the SSA stops at the first complete target and prints that instant last
        assert rows[-1][2] >= 1 and all(row[2] < 1 for row in rows[:-1])


def _model(gg: Path, out: Path, method: str, seeds: int, n_steps: int) -> tuple[Path, float]:
    """The exported site graph of ``gg`` with its action replaced by ``seeds`` seeded runs of
    ``method`` (concentrations reset between them), and the t_end ggc chose."""
    model = out / f"{method}.bngl"
    assert main(["export", "--bngl", str(gg), "--method", method, "-o", str(model)]) == 0
    text = model.read_text()
    body, act = text.rsplit("\n", 2)[0], text.rsplit("\n", 2)[1]
    t_end = float(act.split("t_end=>")[1].split(",")[0])
    runs = []
    for seed in range(1, seeds + 1):
        runs.append(act.replace(",n_steps=>1000", f",n_steps=>{n_steps}")[:-2] + f',seed=>{seed},suffix=>"r{seed}"}})')
        runs.append("resetConcentrations()")
    model.write_text(body + "\n" + "\n".join(runs) + "\n")
    return model, t_end


@pytest.mark.slow
@pytest.mark.parametrize("method", ["ssa", "nf"])
@pytest.mark.parametrize("name", ["tri", "snake5", "star"])
def test_the_mean_completion_time_is_ggcs_exact_one(tmp_path: Path, method: str, name: str) -> None:
    # 200 seeded runs; |mean - exact| < 3.29 standard errors (the exact standard deviation):
    # a false alarm once in 1,000 runs. NFsim has no stop condition: its completion time is
    # the first of 10,000 output times at which a complete target exists, at most t_end/10,000
    # (a thousandth of the mean) late. "tri" docks E to W, so its seed's rate is halved
    # (ggc/emit/_sites.py); without the halving its mean is 0.62 against 0.75, the snake's
    # (whose seed pairs b1 with b1) 2.1 against 1.45.
    gg = GRAMMARS / f"{name}.gg"
    if name == "tri":
        gg = tmp_path / "tri.gg"
        gg.write_text("target tri {\n    a.E -- b.W\n    b.E -- c.W\n    frr = 2\n}\n")
    trials = 200
    model, _t_end = _model(gg, tmp_path, method, trials, 10_000)
    _bng(model)
    times = [_first_completion(tmp_path / f"{method}_r{seed}.gdat") for seed in range(1, trials + 1)]
    assert all(math.isfinite(t) for t in times)
    rs = compile_source(str(gg)).ruleset
    exact = analyse(build_chain(rs, rs.modules or rs.target.size, "ctmc"))
    assert abs(statistics.fmean(times) - exact.expected) < 3.29 * exact.std / math.sqrt(trials)


@pytest.mark.slow
def test_bionetgens_ssa_runs_the_counter_abstraction_like_the_ssa_engine(tmp_path: Path) -> None:
    # The same CTMC, so the same distribution of the number of events in [0, T]. The final rule
    # is left out so that no run is absorbed (BNG 2's run_network crashes when every propensity
    # is zero). Threshold 4 standard errors of the difference.
    import re

    from ggc.emit import bngl_counters
    from ggc.model.species import counter_abstraction
    from ggc.rules.ir import RuleSet
    from ggc.sim import SimParams, get_engine
    from tests.sim.helpers import grammar

    if shutil.which("perl") is None:
        pytest.skip("BNG2.pl needs perl")
    full = grammar("snake5", 3.0)
    rs = RuleSet(full.target, tuple(r for r in full.rules if not r.irreversible), full.free_label, full.frr)
    n, t_end = 6, 20.0
    model = tmp_path / "m.bngl"
    text = bngl_counters.convert(counter_abstraction(rs, n), t_end=t_end)
    model.write_text(text.rsplit("\n", 2)[0] + "\ngenerate_network({overwrite=>1})\n")
    _bng(model)
    assert "0.5*k1" in (tmp_path / "m.net").read_text()  # BNG's symmetry factor for S0 + S0
    run_network = BNG2.parent / "bin" / "run_network"
    theirs = []
    for seed in range(1, 401):
        out = subprocess.run([str(run_network), "-o", str(tmp_path / "run"), "-p", "ssa", "-h", str(seed),
                              "--cdat", "0", "--fdat", "0", str(tmp_path / "m.net"), str(t_end), "1"],
                             capture_output=True, text=True, check=True).stdout
        theirs.append(float(re.search(r"TOTAL STEPS:\s*(\d+)", out).group(1)))  # type: ignore[union-attr]
    ours = [float(get_engine("ssa").run(rs, n, SimParams(max_time=t_end, sample_cap=4), s).steps)
            for s in range(1, 2001)]
    se = math.sqrt(statistics.variance(theirs) / len(theirs) + statistics.variance(ours) / len(ours))
    assert abs(statistics.fmean(theirs) - statistics.fmean(ours)) < 4 * se, (statistics.fmean(theirs),
                                                                             statistics.fmean(ours))
