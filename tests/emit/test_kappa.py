"""Kappa: the site graph (the default) and the counter abstraction, their text and determinism
(KaSim runs them: tests/optional/test_kasim.py)."""

from __future__ import annotations

from ggc import __version__
from ggc.emit import kappa, kappa_counters
from ggc.model.species import counter_abstraction
from tests.sim.helpers import grammar


def test_the_snake_as_a_kappa_site_graph() -> None:
    lines = kappa.convert(grammar("snake5", 3.0), modules=5, source="s.gg").splitlines()
    assert lines[0] == f"// Site graph of 'snake5' written by ggc {__version__} from s.gg"
    assert lines[2] == "%agent: M(l{A h_1 s1_1 s1_2 s2_1 s2_2 s3_1 s3_2 t_1}, N, E, S, W, b1, b2)"
    assert "%var: 'k1' 3" in lines and "%var: 'k7' 1" in lines
    # constructions only between components ({0}: no rate within one; between equal labels
    # at half the rate: KaSim counts both orientations), then bonds break
    assert "'r1' M(l{A}, b1[.]), M(l{A}, b1[.]) -> M(l{h_1}, b1[1]), M(l{s1_1}, b1[1]) @ 'k1' / 2 {0}" in lines
    assert "'r2' M(l{s1_1}, b2[.]), M(l{A}, b1[.]) -> M(l{s1_2}, b2[1]), M(l{s2_1}, b1[1]) @ 'k2' {0}" in lines
    assert "'r5' M(l{h_1}, b1[1]), M(l{s1_1}, b1[1]) -> M(l{A}, b1[.]), M(l{A}, b1[.]) @ 'k5'" in lines
    assert lines[-3:] == ["%init: 5 M(l{A})",
                          "%obs: 'Complete' |M(b1[1]), M(b1[1], b2[2]), M(b1[2], b2[3]), M(b1[3], b2[4]), M(b1[4])|",
                          "%mod: 'Complete' > 0 do $PLOTENTRY; $STOP;"]


def test_communication_keeps_the_bond_and_ports_are_sites() -> None:
    text = kappa.convert(grammar("star"), modules=9)
    assert "'r6' M(l{east_a1_3}, W[1]), M(l{hub_2}, E[1]) -> M(l{east_a1_4}, W[1]), M(l{hub_3}, E[1]) @ 'k6'" in text
    assert "%obs: 'Complete' |M(N[1], E[3], S[5], W[7]), M(S[1], b1[2]), M(b1[2])," in text
    # the hexapod's foot-knee seed pairs b1 with b2
    assert "'r1' M(l{A}, b1[.]), M(l{A}, b2[.]) -> M(l{l1_foot_1}, b1[1]), M(l{l1_knee_1}, b2[1]) @ 'k1' / 2 {0}" in (
        kappa.convert(grammar("hexapod"), modules=23))


def test_the_snake_as_kappa_counters() -> None:
    net = counter_abstraction(grammar("snake5", 3.0), 5)
    lines = kappa_counters.convert(net, source="s.gg").splitlines()
    assert lines[0] == f"// Counter abstraction of 'snake5' written by ggc {__version__} from s.gg"
    assert lines[1:6] == [f"%agent: S{k}()" for k in range(5)]
    # an agent never changes type at a position: reactants are deleted, products created
    assert "'R1' S0(), S0(), . -> ., ., S1() @ 'k1' / 2" in lines and "'R5' S1(), ., . -> ., S0(), S0() @ 'k5'" in lines
    assert lines[-3:] == ["%init: 5 S0()", "%obs: 'Complete' |S4()|", "%mod: |S4()| > 0 do $PLOTENTRY; $STOP;"]
    assert kappa_counters.convert(net, t_end=20).splitlines()[-1] == "%mod: [T] > 20 do $STOP;"


def test_every_reaction_is_a_rule_and_the_text_is_deterministic() -> None:
    net = counter_abstraction(grammar("hexapod"), 23)
    text = kappa_counters.convert(net)
    assert text.count(" -> ") == len(net.reactions)
    assert text == kappa_counters.convert(counter_abstraction(grammar("hexapod"), 23))
    assert kappa.convert(grammar("hexapod"), modules=23) == kappa.convert(grammar("hexapod"), modules=23)
