"""The differential test: the generated C runtime, the Python reference stepper over the same
tables, and the sim package's ``thesis`` engine (its C kernel and its Python twin) run the thesis
scheduler (docs/semantics.md §4) from the same random stream and must produce the same trajectory.

What is compared, attempt for attempt: the attempts at which a rule applies (and that no other
attempt applies one), which rule, which modules play its two sides (C ≡ stepper), every module's
state after each application (C ≡ stepper ≡ sim), and at the end every module's state and its
neighbour list in order (the order matters: a neighbour is drawn by its position in the list).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from ggc.emit import firmware
from ggc.emit.firmware import Event, build_tables, well_mixed_trajectory
from ggc.pipeline import compile_source, compile_text
from ggc.randtree import random_tree, tree_to_gg
from ggc.rules.ir import RuleSet
from ggc.sim.kernel import pykernel
from ggc.sim.kernel.native import load
from ggc.sim.kernel.rng import next_double, seed_rng
from ggc.sim.kernel.state import RC_BUFFER, KernelState
from ggc.sim.model import build_model
from tests.conftest import GRAMMARS
from tests.emit.cbuild import harness, write_tables, xoshiro_uniforms


def run_harness(exe: Path, n: int, attempts: int, seed: int) -> tuple[list[Event], list[int], list[list[int]]]:
    out = subprocess.run([str(exe), str(n), str(attempts), str(seed)], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    events = []
    labels: list[int] = []
    adj: list[list[int]] = []
    for line in out:
        parts = line.split()
        if parts[0] == "labels":
            labels = [int(x) for x in parts[1:]]
        elif parts[0] == "adj":
            adj.append([int(x) for x in parts[2:]])
        else:
            t, r, x, y = map(int, parts)
            events.append(Event(t, r, x, y))
    return events, labels, adj


def replay_states(rs: RuleSet, n: int, events: list[Event]) -> list[tuple[int, ...]]:
    """The states of all modules after each event (from the rules themselves)."""
    code = {lab: i for i, lab in enumerate(rs.labels)}
    label = [code[rs.free_label]] * n
    out = []
    for ev in events:
        r = rs.rule(ev.rule)
        assert (label[ev.x], label[ev.y]) == (code[r.lhs[0]], code[r.lhs[1]])
        label[ev.x], label[ev.y] = code[r.rhs[0]], code[r.rhs[1]]
        out.append(tuple(label))
    return out


def check_against_sim(rs: RuleSet, n: int, attempts: int, seed: int, events: list[Event],
                      states: list[tuple[int, ...]], labels: list[int], adj: list[list[int]],
                      python_kernel: bool) -> None:
    """Drive the sim engine's kernel from event to event and compare."""
    kernel = None if python_kernel else load()
    if not python_kernel and kernel is None:
        pytest.skip("the sim package's C kernel could not be built")
    model = build_model(rs)
    st = KernelState(model, n, seed)
    st.next_sample = 1 << 62  # no sampling: it draws nothing, but it would stop the kernel
    index = {rid: i for i, rid in enumerate(model.rule_ids)}

    def run_to(stop: int) -> None:
        while st.t < stop:
            rc = kernel.thesis_run(st, stop) if kernel is not None else pykernel.thesis_run(st, stop)
            if rc == RC_BUFFER:
                st.thin_samples()

    applied = 0
    for ev, after in zip(events, states):
        run_to(ev.t - 1)
        assert int(st.applied.sum()) == applied, f"the sim applied a rule before attempt {ev.t}"
        before = st.applied.copy()
        run_to(ev.t)
        applied += 1
        assert int(st.applied.sum()) == applied, f"the sim applied nothing at attempt {ev.t}"
        assert int(st.applied[index[ev.rule]]) == int(before[index[ev.rule]]) + 1, f"attempt {ev.t}"
        assert tuple(int(x) for x in st.label) == after, f"states differ after attempt {ev.t}"
    run_to(attempts)
    assert int(st.applied.sum()) == applied
    assert [int(x) for x in st.label] == labels
    sim_adj = [[int(st.adj[m * st.cap + j]) for j in range(int(st.deg[m]))] for m in range(n)]
    assert sim_adj == adj


def differential(rs: RuleSet, n: int, attempts: int, seed: int, tmp: Path, python_prefix: int = 0) -> int:
    tables = build_tables(rs, None)
    write_tables(tmp, firmware.convert(tables))
    exe = harness(tmp)
    events, labels, adj = run_harness(exe, n, attempts, seed)
    # C ≡ the Python stepper over the same tables, from the same stream.
    py_events, py_labels, py_adj = well_mixed_trajectory(tables, n, xoshiro_uniforms(seed), attempts)
    assert events == py_events
    assert (labels, adj) == (py_labels, py_adj)
    states = replay_states(rs, n, events)
    # ≡ the sim package's thesis engine (C kernel), every application.
    check_against_sim(rs, n, attempts, seed, events, states, labels, adj, python_kernel=False)
    if python_prefix:
        # ≡ its Python twin, on a prefix (it is slow).
        k = sum(1 for e in events if e.t <= python_prefix)
        _, pl, pa = well_mixed_trajectory(tables, n, xoshiro_uniforms(seed), python_prefix)
        check_against_sim(rs, n, python_prefix, seed, events[:k], states[:k], pl, pa, python_kernel=True)
    return len(events)


def test_stream_is_the_sims():
    r = seed_rng(12345)
    ours = xoshiro_uniforms(12345)
    assert [next_double(r) for _ in range(1000)] == [next(ours) for _ in range(1000)]


@pytest.mark.parametrize("seed", [1, 2])
def test_hexapod_parity(seed, tmp_path):
    rs = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset
    n_events = differential(rs, 23, 60_000, seed, tmp_path, python_prefix=3_000 if seed == 1 else 0)
    assert n_events > 1000  # the run did something


@pytest.mark.parametrize("size,extra,seed", [(2, 0, 3), (5, 2, 4), (9, 3, 5), (14, 0, 6), (20, 5, 7)])
def test_random_tree_parity(size, extra, seed, tmp_path):
    _, edges = random_tree(size, seed)
    rs = compile_text(tree_to_gg(f"r{size}", edges), frr=3).ruleset
    assert differential(rs, size + extra, 20_000, seed, tmp_path, python_prefix=1_500) > 0


def test_parity_with_fractional_weights(tmp_path):
    rs = compile_source(str(GRAMMARS / "star.gg"), frr=2.5).ruleset
    assert differential(rs, 12, 20_000, 9, tmp_path) > 0


@pytest.mark.slow
def test_hexapod_parity_long(tmp_path):
    rs = compile_source(str(GRAMMARS / "hexapod.gg")).ruleset
    for seed in range(3, 8):
        # 400,000 attempts at FRR 6 apply thousands of rules (4,276 to 7,798 for these seeds);
        # every one was compared above
        assert differential(rs, 30, 400_000, seed, tmp_path) > 4_000


def test_differential_test_can_fail(tmp_path):
    """A runtime that picks the wrong rule must be caught: swap two weights in the C tables."""
    rs = compile_source(str(GRAMMARS / "snake5.gg")).ruleset
    tables = build_tables(rs, None)
    files = firmware.convert(tables)
    src = files["ggc_rules.c"]
    # The free state's candidates: choose by the reversed cumulative order.
    files["ggc_rules.c"] = src.replace("if (x < acc) {", "if (x >= acc) {")
    write_tables(tmp_path, files)
    exe = harness(tmp_path)
    events, _, _ = run_harness(exe, 5, 5_000, 1)
    py_events, _, _ = well_mixed_trajectory(tables, 5, xoshiro_uniforms(1), 5_000)
    assert events != py_events
