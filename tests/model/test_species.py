"""The species network (the counter abstraction BNGL and Kappa write): its species and
reactions, and its completion time checked against an exact CTMC solution."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ggc.model.species import Network, counter_abstraction
from ggc.rules.ir import RuleSet
from tests.sim.helpers import grammar
from tests.sim.test_statistics import exact_snake_time


def test_rsgp_snake_species_are_its_partial_structures() -> None:
    rs = grammar("snake5", 3.0)
    net = counter_abstraction(rs, 5)
    assert sorted(sp.size for sp in net.species) == [1, 2, 3, 4, 5]
    assert len(net.complete) == 1
    # 4 constructions (the first two free modules), 3 reversals.
    assert len(net.reactions) == 7


def test_hexapod_network_is_the_rsgp_chain() -> None:
    net = counter_abstraction(grammar("hexapod"), 23)
    # A free module plus one structure per forward rule applied (34 forward rules).
    assert len(net.species) == 35
    assert len(net.reactions) == len(grammar("hexapod").rules)


def test_too_many_species_is_reported() -> None:
    from ggc.diagnostics import GgcError

    with pytest.raises(GgcError):
        counter_abstraction(grammar("hexapod"), 23, max_species=10)


def _population_time(net: Network, rs: RuleSet, n: int) -> float:
    """Expected time until a complete species exists, by solving the population CTMC."""
    weight = {r.id: float(r.weight) for r in rs.rules}
    sizes = [sp.size for sp in net.species]
    states = [c for c in itertools.product(*(range(n // s + 1) for s in sizes))
              if sum(k * s for k, s in zip(c, sizes)) == n]
    index = {s: i for i, s in enumerate(states)}
    done = {i for i, s in enumerate(states) if any(s[c] > 0 for c in net.complete)}
    a = np.zeros((len(states), len(states)))
    for i, s in enumerate(states):
        if i in done:
            a[i, i] = 1.0
            continue
        for rx in net.reactions:
            k = weight[rx.rule_id] * rx.multiplicity
            if len(rx.reactants) == 1:
                prop = k * s[rx.reactants[0]]
            elif rx.reactants[0] == rx.reactants[1]:
                c = s[rx.reactants[0]]
                prop = k * c * (c - 1) / 2
            else:
                prop = k * s[rx.reactants[0]] * s[rx.reactants[1]]
            if prop == 0:
                continue
            t = list(s)
            for r in rx.reactants:
                t[r] -= 1
            for p in rx.products:
                t[p] += 1
            j = index[tuple(t)]
            a[i, i] += prop
            if j not in done:
                a[i, j] -= prop
    b = np.array([0.0 if i in done else 1.0 for i in range(len(states))])
    start = index[tuple(n if k == net.free else 0 for k in range(len(sizes)))]
    return float(np.linalg.solve(a, b)[start])


@pytest.mark.parametrize("n,w", [(5, 2.0), (6, 3.0), (7, 1.0)])
def test_exported_network_has_the_exact_completion_time(n: int, w: float) -> None:
    rs = grammar("snake5", w)
    net = counter_abstraction(rs, n)
    assert _population_time(net, rs, n) == pytest.approx(exact_snake_time(5, n, w), rel=1e-9)
