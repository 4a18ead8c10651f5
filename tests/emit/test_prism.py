"""PRISM: the counter abstraction's counters and commands, the completion label and the time
reward (Storm checks the numbers: tests/analyze/test_storm.py)."""

from __future__ import annotations

from ggc.emit import prism
from ggc.model.chain import build_chain
from tests.sim.helpers import grammar


def test_the_snake_as_a_prism_ctmc() -> None:
    ch = build_chain(grammar("snake5"), 5, "ctmc")
    lines = prism.convert(ch, source="s.gg").splitlines()
    assert lines[:3] == ["// ggc counter abstraction of target snake5: 5 modules, semantics ctmc",
                         "// source: s.gg", "ctmc"]
    assert "formula complete = c4>=1;" in lines and "  f : [0..5] init 5;" in lines
    assert "  c1 : [0..2] init 0;  // 2 modules" in lines
    # Two free modules meet at rate 3 (the pair's weight per ordered pair, c·(c − 1) of them) …
    assert "  [] !complete & f>=2 -> f*(f-1)*3.0 : (f'=f-2) & (c1'=c1+1);" in lines
    # … a pair breaks at its reversal's weight 1.
    assert "  [] !complete & c1>=1 -> c1*1.0 : (f'=f+2) & (c1'=c1-1);" in lines
    commands = [line for line in lines if line.startswith("  [] ")]
    assert len(commands) == 7  # four constructions and three reversals
    assert lines[-5:] == ['label "complete" = complete;', "", 'rewards "time"', "  true : 1;", "endrewards"]


def test_frr_reweighs_and_is_named() -> None:
    ch = build_chain(grammar("snake5"), 5, "ctmc")
    text = prism.convert(ch, frr=2)
    assert text.splitlines()[:2] == ["// ggc counter abstraction of target snake5: 5 modules, semantics ctmc, "
                                     "FRR 2", "ctmc"]
    assert "f*(f-1)*1.0 :" in text and "c1*f*2.0 :" in text


def test_thesis_semantics_scales_by_the_attempt_rate() -> None:
    # Under the thesis scheduler every rate is N times a probability per attempt.
    ch = build_chain(grammar("snake5"), 5, "thesis")
    text = prism.convert(ch)
    assert "semantics thesis" in text.splitlines()[0]
    rates = [float(line.split(" -> ")[1].split(" : ")[0].rsplit("*", 1)[1])
             for line in text.splitlines() if line.startswith("  [] ")]
    assert rates and all(0 < k <= 5 for k in rates)
