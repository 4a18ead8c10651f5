"""Kappa: the species network as site-less agents, one rule per reaction."""

from __future__ import annotations

from ggc import __version__
from ggc.emit import kappa
from ggc.model.species import counter_abstraction
from tests.sim.helpers import grammar


def test_the_snake_as_kappa() -> None:
    net = counter_abstraction(grammar("snake5", 3.0), 5)
    lines = kappa.convert(net, source="s.gg").splitlines()
    assert lines[0] == f"// Counter abstraction of 'snake5' written by ggc {__version__} from s.gg"
    assert lines[1:6] == [f"%agent: S{k}()" for k in range(5)]
    assert "%var: 'k1' 3" in lines and "%var: 'k7' 1" in lines
    # Both sides of a rule have as many agents: '.' fills the shorter one.
    assert "'R1' S0(), S0() -> S1(), . @ 'k1'" in lines and "'R5' S1(), . -> S0(), S0() @ 'k5'" in lines
    assert lines[-3:] == ["%init: 5 S0()", "%obs: 'Complete' |S4()|", "%mod: [T] > 100 do $STOP;"]
    assert kappa.convert(net, t_end=20).splitlines()[0].endswith(f"ggc {__version__}")
    assert kappa.convert(net, t_end=20).splitlines()[-1] == "%mod: [T] > 20 do $STOP;"


def test_every_reaction_is_a_rule() -> None:
    net = counter_abstraction(grammar("hexapod"), 23)
    text = kappa.convert(net)
    assert text.count(" -> ") == len(net.reactions)
    assert text == kappa.convert(counter_abstraction(grammar("hexapod"), 23))
