"""The linear solvers of ``ggc analyze``: sparse LU, multigrid on reversible chains, and the
Jacobi BiCGSTAB fallback, which must agree; detailed balance found where it holds and refused
where it does not."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp  # type: ignore[import-untyped]

from ggc.analyze import analyse, build_chain
from ggc.analyze.solve import _system, balance
from ggc.commands.main import main
from tests.analyze.helpers import grammar, random_tree_rules
from tests.sim.helpers import GRAMMARS, hand_ruleset

REL = 1e-9


def _close(a: float, b: float, rel: float = REL) -> bool:
    return abs(a - b) <= rel * max(abs(a), abs(b))


def _birth_death(up: list[float], down: list[float]) -> sp.csr_matrix:
    """A = diag(exit) − M of a birth–death chain on 0..n−1 that is killed from the top state."""
    n = len(up) + 1
    m = sp.lil_matrix((n, n))
    for i, (u, d) in enumerate(zip(up, down)):
        m[i, i + 1] = u
        m[i + 1, i] = d
    exit_ = np.asarray(m.sum(axis=1)).ravel()
    exit_[-1] += 0.5  # the killing
    return (sp.diags(exit_) - m.tocsr()).tocsr()


def test_balance_of_a_birth_death_chain_is_the_product_of_ratios() -> None:
    up, down = [2.0, 0.5, 3.0, 1.0], [1.0, 4.0, 0.25, 2.0]
    lp = balance(_birth_death(up, down))
    assert lp is not None
    want = np.concatenate(([0.0], np.cumsum(np.log(up) - np.log(down))))
    assert np.allclose(lp, want, atol=1e-12)


def test_balance_refuses_a_cycle_with_a_drift_and_a_one_way_transition() -> None:
    # 0 → 1 → 2 → 0 faster than back: Kolmogorov's criterion fails
    m = sp.csr_matrix(np.array([[0, 2.0, 1.0], [1.0, 0, 2.0], [2.0, 1.0, 0]]))
    a = (sp.diags(np.asarray(m.sum(axis=1)).ravel() + 0.1) - m).tocsr()
    assert balance(a) is None
    one_way = sp.csr_matrix(np.array([[0, 1.0, 0], [1.0, 0, 1.0], [0, 0, 0]]))
    a = (sp.diags(np.asarray(one_way.sum(axis=1)).ravel() + 0.1) - one_way).tocsr()
    assert balance(a) is None


@pytest.mark.parametrize("semantics", ["thesis", "ctmc"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_rsgp_chains_are_reversible(semantics: str, seed: int) -> None:
    # every rule but the final one has its reversal, and both schedulers balance the pair
    rs = random_tree_rules(9, seed)
    ch = build_chain(rs, 9 + seed % 2, semantics)
    assert balance(_system(ch, ch.weights(6.0)).a) is not None


@pytest.mark.parametrize("semantics,n", [("thesis", 23), ("thesis", 25), ("ctmc", 24)])
def test_multigrid_agrees_with_lu_on_the_hexapod(semantics: str, n: int) -> None:
    ch = build_chain(grammar("hexapod"), n, semantics)
    lu = analyse(ch, 6.0, solver="direct")
    mg = analyse(ch, 6.0, solver="iterative")
    assert (lu.solver, mg.solver) == ("lu", "multigrid")
    assert _close(lu.expected, mg.expected) and _close(lu.std, mg.std, 1e-7)
    for kind, v in lu.applications.items():
        assert _close(v, mg.applications[kind], 1e-8), kind


def test_multigrid_figures_are_the_same_on_every_run() -> None:
    # pyamg's set-up draws from np.random; the report must not change from run to run.
    ch = build_chain(grammar("hexapod"), 24, "ctmc")
    first = analyse(ch, 6.0, solver="iterative")
    np.random.seed(12345)
    again = analyse(ch, 6.0, solver="iterative")
    assert (again.expected, again.std, again.applications) == (first.expected, first.std, first.applications)


def test_multigrid_agrees_with_lu_at_extreme_frr() -> None:
    # stiff: at FRR 40 reversals are rare, at FRR 1 completion is very slow
    ch = build_chain(random_tree_rules(12, 4), 12, "thesis")
    for frr in (1.0, 40.0):
        assert _close(analyse(ch, frr, solver="direct").expected, analyse(ch, frr, solver="iterative").expected)


def test_a_chain_without_reversals_falls_back_to_jacobi_bicgstab() -> None:
    # a − b − c with no reversal: 3 free → dimer + 1 free → complete, N = 3, FRR m
    m = 2.0
    rs = hand_ruleset([("a", "b"), ("b", "c")], [
        ("construct", ("A", "A"), ("R", "S"), m, None),
        ("construct", ("S", "A"), ("T", "U"), m, None),
    ])
    ch = build_chain(rs, 3, "ctmc")
    assert balance(_system(ch, ch.weights()).a) is None
    lu, it = analyse(ch, solver="direct"), analyse(ch, solver="iterative")
    assert it.solver == "bicgstab"
    # mass action: A+A at rate m·C(3,2) = 3m, then S+A at rate m·1·1
    assert math.isclose(lu.expected, 1 / (3 * m) + 1 / m, rel_tol=1e-12)
    assert _close(lu.expected, it.expected) and _close(lu.std, it.std)


def test_unknown_solver_is_refused() -> None:
    ch = build_chain(grammar("snake5"), 5, "thesis")
    with pytest.raises(ValueError, match="solver"):
        analyse(ch, solver="magic")


def test_cli_reports_the_solver(tmp_path: Path) -> None:
    out = tmp_path / "a.json"
    assert main(["analyze", str(GRAMMARS / "snake5.gg"), "--format", "json", "--curve-points", "0",
                 "--solver", "iterative", "-o", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["solver"] == "multigrid" and doc["expected_time"] > 0
    assert main(["analyze", str(GRAMMARS / "snake5.gg"), "--solver", "magic"]) == 2


@pytest.mark.slow
def test_a_140000_state_chain_is_solved_and_consistent() -> None:
    """The verify benchmark's 40-module tree (seed 2): 1.4e5 states, where the LU does not finish.
    Consistency that does not depend on the solver: every construction not undone builds one of
    the 39 edges, and the mean lies in the range the leading eigenvalue allows."""
    sys.path.insert(0, "benchmarks")
    from verify import random_tree_source  # type: ignore[import-not-found]

    from ggc.pipeline import compile_text

    rs = compile_text(random_tree_source(40, 2)).ruleset
    ch = build_chain(rs, 40, "thesis")
    assert ch.n_states == 141_169
    res = analyse(ch, 6.0)
    assert res.solver == "multigrid"
    ap = res.applications
    assert abs(ap["construct"] - ap["destroy"] - 39) < 1e-5
    assert abs(ap["forward"] - ap["reversal"] - (len(rs.forward_rules))) < 1e-4
    assert 4e5 < res.expected < 7e5 and 0.8 < res.std / res.expected < 1.2
