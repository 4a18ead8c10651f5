"""``ggc export --prism`` as Storm reads it in its default mode (no PRISM-compatibility flag):
the model and its properties file, as written, for every target of grammars/; both properties
agree with ggc's exact analysis to 1e-6, and Storm says nothing while parsing, building and
checking them."""

from __future__ import annotations

from pathlib import Path

import pytest

from ggc.analyze import analyse
from ggc.analyze.solve import completion_curve
from ggc.commands.main import main
from ggc.model.chain import build_chain
from ggc.pipeline import compile_source
from tests.optional.exports import CASES, case_id

stormpy = pytest.importorskip("stormpy", reason="Storm's Python binding: pip install 'ggc-robotics[test]'")


def _storm(model: Path, props: Path) -> dict[str, float]:
    """Every property of ``props`` checked by Storm on ``model``, by name, at the initial state."""
    from ggc.analyze.storm import storm_environment

    prog = stormpy.parse_prism_program(str(model))  # Storm's default mode
    properties = stormpy.parse_properties(props.read_text(), prog)
    built = stormpy.build_model(prog, properties)
    out = {}
    for prop in properties:
        res = stormpy.model_checking(built, prop, only_initial_states=True, environment=storm_environment())
        out[prop.get_name()] = float(res.get_value(built.initial_states[0]))
    return out


def _quiet(capfd: pytest.CaptureFixture[str]) -> None:
    out, err = capfd.readouterr()
    assert "WARN" not in out + err and "ERROR" not in out + err, out + err


@pytest.mark.parametrize(("path", "target"), CASES, ids=case_id)
def test_storm_checks_the_export_as_written(tmp_path: Path, path: Path, target: str,
                                            capfd: pytest.CaptureFixture[str]) -> None:
    rs = compile_source(str(path), target=target).ruleset
    chain = build_chain(rs, rs.modules or rs.target.size, "ctmc")
    ours = analyse(chain)
    # Storm's and ggc's time-bounded probabilities cost time in proportion to the bound on
    # these stiff chains (the hexapod's takes minutes at its mean, 4,380): from 20 modules on,
    # the bound is a tenth of the mean, given with --within.
    short = rs.target.size >= 20
    model = tmp_path / "m.prism"
    within_option = ["--within", f"{ours.expected / 10:.6g}"] if short else []
    assert main(["export", "--prism", str(path), "--target", target, "--semantics", "ctmc", "-o", str(model),
                 *within_option]) == 0
    props = tmp_path / "m.props"
    capfd.readouterr()
    values = _storm(model, props)
    _quiet(capfd)
    assert values["expected_time"] == pytest.approx(ours.expected, rel=1e-6)
    within = float(props.read_text().split("const double t_within = ")[1].split(";")[0])
    # the default bound is the expected time
    assert within == pytest.approx(ours.expected / 10 if short else ours.expected, rel=1e-5)
    _times, probability = completion_curve(chain, chain.weights(None), within, 2)
    assert 1e-4 < values["complete_within"] < 0.95
    assert values["complete_within"] == pytest.approx(float(probability[-1]), rel=1e-6)


def test_the_thesis_scheduler_and_a_given_bound(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    # --semantics thesis: the expected time in frames; --within and --props as given
    from tests.conftest import GRAMMARS

    snake, model, props = GRAMMARS / "snake5.gg", tmp_path / "s.prism", tmp_path / "other.props"
    assert main(["export", "--prism", str(snake), "--semantics", "thesis", "--within", "30",
                 "--props", str(props), "-o", str(model)]) == 0
    assert not (tmp_path / "s.props").exists()
    capfd.readouterr()
    values = _storm(model, props)
    _quiet(capfd)
    rs = compile_source(str(snake)).ruleset
    chain = build_chain(rs, 5, "thesis")
    assert values["expected_time"] == pytest.approx(analyse(chain).expected, rel=1e-6)
    assert 0.5 < values["complete_within"] < 1  # Poisson-timed attempts: only the mean is the scheduler's


def test_the_prism_dialect_needs_storms_compatibility_flag(tmp_path: Path) -> None:
    from tests.conftest import GRAMMARS

    model = tmp_path / "p.prism"
    assert main(["export", "--prism", str(GRAMMARS / "snake5.gg"), "--dialect", "prism", "-o", str(model)]) == 0
    with pytest.raises(RuntimeError, match="Markovian commands"):
        stormpy.parse_prism_program(str(model))
    values = stormpy.parse_prism_program(str(model), prism_compatibility=True)
    assert values.nr_modules == 1
