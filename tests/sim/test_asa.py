"""ASA's broadcast decisions (docs/semantics.md §5) on hand-set component sizes."""

from __future__ import annotations

import pytest

from ggc.sim.asa import ASAParams, broadcast
from ggc.sim.kernel import KernelState
from ggc.sim.model import build_model
from tests.sim.helpers import grammar


def _state(sizes: list[int], seeded: list[bool]) -> KernelState:
    # Only the component table matters here: broadcast reads csize and cseed, and writes cdecomp.
    st = KernelState(build_model(grammar("snake5")), len(sizes), 3)
    st.csize[:] = sizes
    st.cseed[:] = [1 if s else 0 for s in seeded]
    return st


def test_a_larger_size_makes_every_smaller_receiver_decompose() -> None:
    st = _state([5, 3, 3, 1], [True, True, True, False])
    rng = list(st.rng)
    assert broadcast(st, ASAParams(mpp=1.0, psplit=0.0)) == (3, 6)
    assert list(st.cdecomp) == [0, 1, 1, 0]
    assert st.rng == rng  # MPP 1 and Psplit 0 draw nothing


@pytest.mark.parametrize("psplit,expected", [(0.0, [0, 0, 0]), (1.0, [1, 1, 0])])
def test_equal_sizes_decompose_with_probability_psplit(psplit: float, expected: list[int]) -> None:
    st = _state([4, 4, 2], [True, True, False])
    assert broadcast(st, ASAParams(psplit=psplit)) == (2, 2)
    assert list(st.cdecomp) == expected


def test_mpp_zero_delivers_nothing_and_draws_nothing() -> None:
    st = _state([5, 3, 2], [True, True, True])
    rng = list(st.rng)
    assert broadcast(st, ASAParams(mpp=0.0, psplit=1.0)) == (3, 0)
    assert not st.cdecomp.any() and st.rng == rng


def test_a_message_probability_strictly_between_0_and_1_draws() -> None:
    st = _state([5, 3, 2], [True, True, True])
    rng = list(st.rng)
    sent, received = broadcast(st, ASAParams(mpp=0.5))
    assert sent == 3 and 0 <= received <= 6 and st.rng != rng
