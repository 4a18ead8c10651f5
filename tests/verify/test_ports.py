"""Ports and geometry in the verifier: ported rule sets are verified with their ports (port-respecting
subtrees, no port used twice, no overlap on the lattice, completeness with ports), and every
report says whether they were checked."""

from __future__ import annotations

import itertools
import json
import random
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ggc.commands.main import main as ggc
from ggc.emit import verify_json, verify_junit, verify_text
from ggc.inputs import read_source
from ggc.model.geometry import STEP
from ggc.pipeline import compile_source, load, rule_set_names
from ggc.rules.ir import RuleKind, RuleSet
from ggc.verify.geometry import component_fault, verifier_types
from ggc.verify.run import run
from tests.conftest import GRAMMARS
from tests.model.helpers import lattice_rsgp

COLLISION = GRAMMARS / "failing" / "collision.gg"
CHECKED = {"ports": "checked", "geometry": "checked", "final_labels": True, "not_applicable_because": None}


def _targets() -> list[tuple[Path, str]]:
    """Every target of every file in grammars/ (a grammar block's target too)."""
    out: dict[tuple[Path, str], None] = {}
    for path in sorted(GRAMMARS.glob("*.gg")):
        source = read_source(str(path))
        for name in rule_set_names(source):
            out[(path, load(source, name).ruleset.target.name)] = None
    return list(out)


def _size(path: Path, target: str) -> int:
    return compile_source(str(path), target).ruleset.target.size


LAYOUT_CASES = [pytest.param(p, t, marks=[pytest.mark.slow] if _size(p, t) > 30 else [], id=t)
                for p, t in _targets()]


@pytest.mark.parametrize(("path", "target"), LAYOUT_CASES)
def test_layout_output_of_every_target_passes_with_ports_checked(
        path: Path, target: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rules = tmp_path / "rules.json"
    assert ggc(["compile", str(path), "--target", target, "--layout", "-o", str(rules)]) == 0
    capsys.readouterr()
    assert ggc(["verify", str(rules), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["verdict"] == "pass" and doc["checks"] == CHECKED
    claims = {c["name"]: c["verdict"] for c in doc["all_n"]["claims"]}
    assert all(claims[k] == "proved" for k in ("safety", "completion", "reversibility", "stability"))
    assert doc["all_n"]["claims"][0]["text"].endswith(
        "are port-respecting subtrees of the target that use no port twice and do not overlap on the lattice")
    if doc["target"]["modules"] <= 10:
        n = str(doc["target"]["modules"])
        assert ggc(["verify", str(rules), "--modules", n]) == 0
        text = capsys.readouterr().out
        assert "port-respecting subtrees of the target, use no port twice and do not overlap" in text


def test_the_collision_grammar_fails_safety_naming_the_rule_and_the_structure(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert ggc(["verify", str(COLLISION)]) == 1
    text = capsys.readouterr().out
    assert text.splitlines()[1].startswith("ports and geometry: checked")
    assert ("the component (made by rule r7) overlaps itself on the lattice: modules e1 and a1 land on one "
            "cell (a collision)") in text
    assert "malformed: 1 x (5 modules) c2(b2(a1), d2(e1))  [a collision on the lattice]" in text
    rep = run(load(read_source(str(COLLISION))).ruleset, modules=(5, 5))
    safety = rep.runs[0].findings[0]
    assert safety.verdict == "fail" and safety.trace is not None
    assert [s.rule for s in safety.trace.steps] == [1, 3, 5, 7]
    proof = run(load(read_source(str(COLLISION))).ruleset).all_n
    assert proof is not None and proof.claim("safety").verdict == "fail"
    assert proof.claim("safety").text.endswith("forms for every N >= 5")
    assert proof.claim("safety").details == ("malformed: c2(b2(a1), d2(e1))",)


def _used_port_mutant(rs: RuleSet, rng: random.Random) -> RuleSet | None:
    """``rs`` with one construct's port on its non-free side edited to a port its module
    already uses (the port of the edge the rule that gave it its label made or talked over)."""
    producers = {}
    for r in rs.rules:
        if r.is_forward and r.kind is not RuleKind.DESTROY:
            for side in (0, 1):
                producers.setdefault(r.rhs[side], (r, side))
    choices = [r for r in rs.forward_rules if r.kind is RuleKind.CONSTRUCT and r.lhs[0] in producers]
    if not choices:
        return None
    r = rng.choice(choices)
    p, side = producers[r.lhs[0]]
    used = p.ports[side]
    if used == r.ports[0]:
        return None
    edited = replace(r, ports=(used, r.ports[1]))
    return replace(rs, rules=tuple(edited if x.id == r.id else x for x in rs.rules))


def test_a_rule_edited_to_a_used_port_fails(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rules = tmp_path / "star.json"
    assert ggc(["compile", str(GRAMMARS / "star.gg"), "--layout", "-o", str(rules)]) == 0
    doc = json.loads(rules.read_text())
    # r2 docks the hub to north_a1; give it the port north_a1 already uses for north_a2 (r1).
    assert doc["rules"][1]["lhs"][0] == doc["rules"][0]["rhs"][1]
    doc["rules"][1]["ports"][0] = doc["rules"][0]["ports"][1]
    rules.write_text(json.dumps(doc))
    capsys.readouterr()
    assert ggc(["verify", str(rules)]) == 1
    text = capsys.readouterr().out
    assert "the component (made by rule r2) uses port E of module north_a1:2 for two edges" in text
    assert "  FAIL      safety               a malformed structure (3 modules" in text


@pytest.mark.parametrize("seed", range(12))
def test_random_lattice_trees_pass_and_used_port_mutants_fail(seed: int) -> None:
    rng = random.Random(seed)
    n = rng.randint(3, 8)
    rs = lattice_rsgp(n, seed)
    explicit = run(rs, modules=(n, n))
    assert explicit.verdict == "pass" and explicit.checks.ported
    proof = run(rs)
    assert proof.verdict == "pass" and proof.all_n is not None and proof.all_n.bound == n
    mutant = _used_port_mutant(rs, rng)
    assert mutant is not None  # from 3 modules on, some construct docks at a module with an edge
    bad = run(mutant, modules=(n, n))
    safety = bad.runs[0].findings[0]
    assert bad.verdict == "fail" and safety.verdict == "fail"
    assert "uses port" in safety.details[-1] and "made by rule r" in safety.details[-1]
    all_n = run(mutant).all_n
    assert all_n is not None and all_n.claim("safety").verdict == "fail"


def test_reports_say_when_ports_are_not_applicable() -> None:
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    rep = run(rs, modules=(5, 5))
    assert not rep.checks.ported
    line = verify_text.convert(rep).splitlines()[1]
    assert line == "ports and geometry: not applicable (the rules carry no ports); complete means the target's shape"
    assert json.loads(verify_json.convert(rep))["checks"] == {
        "ports": "not applicable", "geometry": "not applicable", "final_labels": False,
        "not_applicable_because": "the rules carry no ports"}
    xml = verify_junit.convert(rep)
    assert '<property name="ports" value="not applicable"/>' in xml
    assert '<property name="not_applicable_because" value="the rules carry no ports"/>' in xml
    ported = run(lattice_rsgp(5, 1), modules=(5, 5))
    assert '<property name="geometry" value="checked"/>' in verify_junit.convert(ported)
    partly = compile_source(str(GRAMMARS / "star.gg")).ruleset  # some target edges name ports
    assert "(rule r1 names no port on one of its sides)" in verify_text.convert(run(partly, modules=(9, 9)))


# -- component_fault against a brute-force oracle ------------------------------------------

def _oracle(adj: list[list[int]], ports: list[list[int]], tadj: list[list[int]],
            tports: list[list[int]]) -> str | None:
    """What is wrong with a ported tree, decided independently: a repeated port, then two
    modules on one cell (placed from the last module), then no port-keeping injective map."""
    n = len(adj)
    if any(len(set(p)) < len(p) for p in ports):
        return "uses port"
    where = {n - 1: ((0, 0), 0)}
    stack = [n - 1]
    while stack:
        u = stack.pop()
        (x, y), turn = where[u]
        for v, p in zip(adj[u], ports[u]):
            if v not in where:
                q = ports[v][adj[v].index(u)]
                d = (turn + p) % 4
                where[v] = ((x + STEP[d][0], y + STEP[d][1]), (d + 2 - q) % 4)
                stack.append(v)
    if len({c for c, _turn in where.values()}) < n:
        return "overlaps"
    tedges = {(a, b, tports[a][i], tports[b][tadj[b].index(a)]) for a in range(len(tadj))
              for i, b in enumerate(tadj[a])}
    edges = [(u, v, ports[u][i], ports[v][adj[v].index(u)]) for u in range(n) for i, v in enumerate(adj[u])]
    for image in itertools.permutations(range(len(tadj)), n):
        if all((image[u], image[v], p, q) in tedges for u, v, p, q in edges):
            return None
    return "is not a port-respecting subtree"


@st.composite
def ported_trees(draw: st.DrawFn, max_n: int) -> tuple[list[list[int]], list[list[int]]]:
    n = draw(st.integers(1, max_n))
    adj: list[list[int]] = [[] for _ in range(n)]
    ports: list[list[int]] = [[] for _ in range(n)]
    for v in range(1, n):
        u = draw(st.integers(0, v - 1))
        adj[u].append(v)
        adj[v].append(u)
        ports[u].append(draw(st.integers(0, 3)))
        ports[v].append(draw(st.integers(0, 3)))
    return adj, ports


@settings(max_examples=300, deadline=None)
@given(st.integers(2, 7), st.integers(0, 10_000), ported_trees(5))
def test_component_fault_agrees_with_a_brute_force_oracle(
        size: int, seed: int, tree: tuple[list[list[int]], list[list[int]]]) -> None:
    types = verifier_types(lattice_rsgp(size, seed))
    assert types.ported
    t = types.ruleset.target
    index = {name: i for i, name in enumerate(t.nodes)}
    tadj: list[list[int]] = [[] for _ in t.nodes]
    tports: list[list[int]] = [[] for _ in t.nodes]
    for (u, v), (pu, pv) in zip(t.edges, t.edge_ports):
        assert pu is not None and pv is not None
        tadj[index[u]].append(index[v])
        tadj[index[v]].append(index[u])
        tports[index[u]].append("NESW".index(pu))
        tports[index[v]].append("NESW".index(pv))
    adj, ports = tree
    tid = types.intern(tuple(0 for _ in adj), tuple(map(tuple, adj)), tuple(map(tuple, ports)))
    want = _oracle(adj, ports, tadj, tports)
    got = component_fault(types, tid)
    if want is None:
        assert got is None
    else:
        assert got is not None and got.startswith(want)
