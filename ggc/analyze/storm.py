"""Storm (stormpy) on ggc's PRISM export: the independent check of ``ggc analyze``.

Only imported by tests and benchmarks; stormpy is in the ``test`` extra, not a dependency.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

__all__ = ["StormResult", "storm_check", "storm_environment"]


@dataclass(frozen=True, slots=True)
class StormResult:
    value: float
    states: int
    transitions: int
    build_seconds: float
    check_seconds: float


def storm_environment(precision: str = "1/1000000000000", method: str = "GAUSS_SEIDEL") -> Any:
    """Storm's native linear equation solver with a relative precision (default 1e-12)."""
    import stormpy  # type: ignore[import-untyped]
    import stormpy.environments as E  # type: ignore[import-untyped]

    env = E.Environment()
    se = env.solver()
    se.set_linear_equation_solver_type(E.EquationSolverType.NATIVE)
    nat = se.native()
    nat.method = getattr(E.NativeLinearEquationSolverMethod, method)
    nat.precision = stormpy.Rational(precision)
    nat.relative_termination_criterion = True
    nat.maximal_number_of_iterations = 10**9
    return env


def storm_check(path: str, prop: str, exact: bool = False, environment: Any = None,
                precise: bool = True) -> StormResult:
    """Parse the PRISM file, build the model (``exact``: rational arithmetic), and check one
    property at the initial state, with ``environment``, else (``precise``) Gauss-Seidel to a
    relative 1e-12, else Storm's defaults. Times are Storm's build and check, measured here."""
    import stormpy

    t0 = time.perf_counter()
    prog = stormpy.parse_prism_program(path, prism_compatibility=True)
    props = stormpy.parse_properties(prop, prog)
    if exact:
        model = stormpy.build_model[stormpy.Rational](prog, props)
    else:
        model = stormpy.build_model(prog, props)
    t1 = time.perf_counter()
    env = environment
    if env is None and precise and not exact:
        env = storm_environment()
    if env is None:
        res = stormpy.model_checking(model, props[0], only_initial_states=True)
    else:
        res = stormpy.model_checking(model, props[0], only_initial_states=True, environment=env)
    value = res.get_value(model.initial_states[0])
    t2 = time.perf_counter()
    return StormResult(float(value), int(model.nr_states), int(model.nr_transitions), t1 - t0, t2 - t1)
