"""ggc's exact numbers against Storm on the PRISM export (1e-6 relative): expected times,
time-bounded completion probabilities, and the state space itself."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest

from ggc.analyze import analyse, build_chain
from ggc.analyze.solve import completion_curve
from ggc.emit import jani, prism
from tests.analyze.helpers import grammar, random_tree_rules, trimer

stormpy = pytest.importorskip("stormpy", reason="Storm's Python binding: pip install 'ggc-robotics[test]'")

from ggc.analyze.storm import storm_check  # noqa: E402

TIME = 'R{"time"}=? [ F "complete" ]'


def _write(tmp_path: Path, text: str, name: str = "m.prism") -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("semantics", ["ctmc", "thesis"])
def test_hexapod_expected_time_and_states_agree_with_storm(tmp_path: Path, semantics: str) -> None:
    ch = build_chain(grammar("hexapod"), 23, semantics)
    ours = analyse(ch, frr=6)
    st = storm_check(_write(tmp_path, prism.convert(ch, frr=6)), TIME)
    assert st.states == ch.n_states
    assert st.value == pytest.approx(ours.expected, rel=1e-6)
    # the twin: a different FRR is told apart
    assert st.value != pytest.approx(analyse(ch, frr=6.01).expected, rel=1e-6)


@pytest.mark.parametrize(("size", "seed", "extra"), [(5, 1, 1), (6, 2, 0), (7, 4, 1)])
@pytest.mark.parametrize("semantics", ["ctmc", "thesis"])
def test_random_trees_agree_with_storm(tmp_path: Path, size: int, seed: int, extra: int,
                                       semantics: str) -> None:
    ch = build_chain(random_tree_rules(size, seed), size + extra, semantics)
    ours = analyse(ch, frr=3)
    st = storm_check(_write(tmp_path, prism.convert(ch, frr=3)), TIME)
    assert st.states == ch.n_states
    assert st.value == pytest.approx(ours.expected, rel=1e-6)


def test_trimer_exact_fraction(tmp_path: Path) -> None:
    # Storm's exact mode gives a fraction; the ctmc closed form at m = 2 is 1/6 + 1/2 + 1/12
    ch = build_chain(trimer(2.0), 3, "ctmc")
    st = storm_check(_write(tmp_path, prism.convert(ch)), TIME, exact=True)
    assert Fraction(st.value).limit_denominator(1000) == Fraction(1, 6) + Fraction(1, 2) + Fraction(1, 12)
    assert analyse(ch).expected == pytest.approx(st.value, rel=1e-12)


@pytest.mark.parametrize("t", [0.5, 2.0, 6.0])
def test_time_bounded_completion_agrees_with_storm(tmp_path: Path, t: float) -> None:
    ch = build_chain(random_tree_rules(6, 2), 7, "ctmc")
    w = ch.weights(2)
    path = _write(tmp_path, prism.convert(ch, frr=2))
    st = storm_check(path, f'P=? [ F<={t} "complete" ]')
    _grid, probs = completion_curve(ch, w, t, 2)
    assert st.value > 1e-3
    assert probs[-1] == pytest.approx(st.value, rel=1e-6)


def test_export_prism_cli_is_deterministic(tmp_path: Path) -> None:
    from ggc.commands.main import main

    a, b = tmp_path / "a.prism", tmp_path / "b.prism"
    hexapod = str(Path(__file__).resolve().parents[2] / "grammars" / "hexapod.gg")
    assert main(["export", "--prism", hexapod, "--frr", "6", "-o", str(a)]) == 0
    assert main(["export", "--prism", hexapod, "--frr", "6", "-o", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()
    st = storm_check(str(a), TIME)
    assert st.value == pytest.approx(analyse(build_chain(grammar("hexapod"), 23, "ctmc"), frr=6).expected,
                                     rel=1e-6)


def _storm_jani(path: str) -> tuple[float, int]:
    from ggc.analyze.storm import storm_environment

    model, props = stormpy.parse_jani_model(path)
    built = stormpy.build_model(model, props)
    res = stormpy.model_checking(built, props[0], only_initial_states=True, environment=storm_environment())
    return float(res.get_value(built.initial_states[0])), int(built.nr_states)


@pytest.mark.parametrize("semantics", ["ctmc", "thesis"])
def test_jani_export_agrees_with_storm(tmp_path: Path, semantics: str) -> None:
    # the JANI model's own property, expected time to completion, is ggc's expected time
    ch = build_chain(grammar("hexapod"), 24, semantics)
    path = _write(tmp_path, jani.convert(ch, frr=6), "m.jani")
    value, states = _storm_jani(path)
    assert states == ch.n_states
    assert value == pytest.approx(analyse(ch, frr=6).expected, rel=1e-6)


def test_jani_export_of_a_random_tree_and_its_cli(tmp_path: Path) -> None:
    from ggc.commands.main import main

    ch = build_chain(random_tree_rules(7, 3), 8, "ctmc")
    value, states = _storm_jani(_write(tmp_path, jani.convert(ch, frr=3), "t.jani"))
    assert states == ch.n_states and value == pytest.approx(analyse(ch, frr=3).expected, rel=1e-6)
    a, b = tmp_path / "a.jani", tmp_path / "b.jani"
    snake = str(Path(__file__).resolve().parents[2] / "grammars" / "snake5.gg")
    for out in (a, b):
        assert main(["export", "--jani", snake, "--semantics", "thesis", "-o", str(out)]) == 0
    assert a.read_bytes() == b.read_bytes()
    doc = json.loads(a.read_text())
    assert doc["jani-version"] == 1 and doc["type"] == "ctmc" and doc["properties"][0]["name"] == "time"
    value, _ = _storm_jani(str(a))
    assert value == pytest.approx(analyse(build_chain(grammar("snake5"), 5, "thesis")).expected, rel=1e-6)
