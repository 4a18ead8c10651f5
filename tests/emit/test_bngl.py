"""BNGL: the site graph (the default) and the counter abstraction, their text and determinism
(BioNetGen runs them: tests/optional/test_bionetgen.py)."""

from __future__ import annotations

import pytest

from ggc import __version__
from ggc.diagnostics import GgcError
from ggc.emit import bngl, bngl_counters
from ggc.model.species import counter_abstraction
from ggc.rules.ir import Provenance, RuleSet, Step
from tests.sim.helpers import grammar


def test_the_snake_as_a_bngl_site_graph() -> None:
    lines = bngl.convert(grammar("snake5", 3.0), modules=5, t_end=14.5, source="s.gg").splitlines()
    assert lines[:4] == [f"# Site graph of 'snake5' written by ggc {__version__} from s.gg",
                         "# one molecule M per module: its label is the state of l, its docking ports are components",
                         "# 7 rules, N = 5.", "begin model"]
    assert "  M(l~A~h_1~s1_1~s1_2~s2_1~s2_2~s3_1~s3_2~t_1,N,E,S,W,b1,b2)" in lines
    assert lines[lines.index("begin seed species") + 1] == "  M(l~A,N,E,S,W,b1,b2) 5"
    assert "  Species Complete M(b1!1).M(b1!1,b2!2).M(b1!2,b2!3).M(b1!3,b2!4).M(b1!4)" in lines
    # a construction joins two complexes (a seed between equal labels at half its rate), a
    # destruction splits one
    assert "  r1: M(l~A,b1) + M(l~A,b1) -> M(l~h_1,b1!1).M(l~s1_1,b1!1) 0.5*k1" in lines
    assert "  r2: M(l~s1_1,b2) + M(l~A,b1) -> M(l~s1_2,b2!1).M(l~s2_1,b1!1) k2" in lines
    assert "  r5: M(l~h_1,b1!1).M(l~s1_1,b1!1) -> M(l~A,b1) + M(l~A,b1) k5" in lines
    assert lines[-1] == 'simulate({method=>"ssa",t_end=>14.5,n_steps=>1000,stop_if=>"Complete>0.5",print_on_stop=>1})'
    nf = bngl.convert(grammar("snake5"), modules=6, t_end=20, method="nf").splitlines()
    assert nf[-1] == 'simulate({method=>"nf",t_end=>20,n_steps=>1000,param=>"-bscb"})'
    assert "  M(l~A,N,E,S,W,b1,b2) 6" in nf


def test_ports_name_the_bonds() -> None:
    text = bngl.convert(grammar("hexapod"), modules=23, t_end=1)
    # the legs hang from their branch module's N and S ports; a foot-knee seed pairs b1 with b2
    assert "  r1: M(l~A,b1) + M(l~A,b2) -> M(l~l1_foot_1,b1!1).M(l~l1_knee_1,b2!1) 0.5*k1" in text
    assert "  r3: M(l~l1_hip_1,S) + M(l~A,N) -> M(l~l1_hip_2,S!1).M(l~b1_1,N!1) k3" in text


def test_a_rule_without_its_edge_is_refused() -> None:
    rs = grammar("snake5")
    bare = RuleSet(rs.target, tuple(type(r)(r.id, r.kind, r.lhs, r.rhs, r.weight, r.reverse_of, r.irreversible,
                                            r.ports, Provenance(Step.GIVEN)) for r in rs.rules),
                   rs.free_label, rs.frr)
    with pytest.raises(GgcError) as err:
        bngl.convert(bare, modules=5, t_end=1)
    assert err.value.diagnostics[0].code == "no-provenance"


def test_the_snake_as_bngl_counters() -> None:
    net = counter_abstraction(grammar("snake5", 3.0), 5)
    lines = bngl_counters.convert(net, t_end=100, source="s.gg").splitlines()
    assert lines[:3] == [f"# Counter abstraction of 'snake5' written by ggc {__version__} from s.gg",
                         "# 5 species, 7 reactions, N = 5.", "begin model"]
    assert "  k1 3  # r1 [construct] A   A => h:1 - s1:1" in lines
    assert lines[lines.index("begin seed species") + 1] == "  S0() 5"
    assert "  Molecules Complete S4()" in lines
    assert "  R1: S0() + S0() -> S1() k1" in lines and "  R7: S3() -> S0() + S2() k7" in lines
    assert lines[-1] == 'simulate({method=>"ssa",t_end=>100,n_steps=>1000,stop_if=>"Complete>0.5",print_on_stop=>1})'
    # too few modules to complete: no Complete observable, no stop condition
    short = bngl_counters.convert(counter_abstraction(grammar("snake5"), 3), t_end=2.5).splitlines()
    assert not any("Complete" in line for line in short)
    assert short[-1] == 'simulate({method=>"ssa",t_end=>2.5,n_steps=>1000})'


def test_bngl_text_is_deterministic() -> None:
    rs = grammar("star")
    assert bngl.convert(rs, modules=9, t_end=1) == bngl.convert(grammar("star"), modules=9, t_end=1)
    a = bngl_counters.convert(counter_abstraction(rs, 9), t_end=1)
    assert a == bngl_counters.convert(counter_abstraction(rs, 9), t_end=1)
    assert a.count("->") == len(counter_abstraction(rs, 9).reactions)
