"""The Python twin of ``_kernel.c``: the same algorithm, draw for draw, so that a trial gives
identical results with or without a C compiler (only 20-50 times slower).

Every function mirrors the C function of the same name; keep them in step.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ggc.sim.kernel.rng import next_double
from ggc.sim.kernel.state import GROUP, RC_BUFFER, RC_CHECK, RC_STOP, KernelState

__all__ = ["thesis_run", "ssa_run"]


class _S:
    """The state as Python lists (fast element access); written back by :meth:`store`."""

    ARRAYS = ("r_kind", "r_lhs0", "r_lhs1", "r_rhs0", "r_rhs1", "r_rev", "r_weight", "cand_start",
              "cand_count", "rev_start", "rev_count", "cand_rule", "cand_side", "cand_cum",
              "cand_total", "rev_total", "label", "deg", "adj", "comp", "csize", "cseed", "cdecomp",
              "free_ids", "nsize", "qa", "qb", "mark", "lab_members", "lab_pos", "lab_n",
              "edge_count", "prop", "applied", "s_time", "s_max", "s_seeds", "s_hist", "lab_rule_start",
              "lab_rules", "gsum", "gdirty")
    MUTABLE = ("label", "deg", "adj", "comp", "csize", "cseed", "cdecomp", "free_ids", "nsize",
               "qa", "qb", "mark", "lab_members", "lab_pos", "lab_n", "edge_count", "prop", "applied",
               "gsum", "gdirty",
               "s_time", "s_max", "s_seeds", "s_hist")
    SCALARS = ("n", "cap", "n_labels", "n_rules", "target_size", "nfree", "maxsize", "nseeds", "gen",
               "pending_t", "has_pending", "t", "time", "fired", "check_comp", "sample_every",
               "next_sample", "sample_dt", "next_sample_time", "nsamples", "sample_cap", "n_groups",
               "prop_ready")

    # Set from the KernelState in __init__ (declared for the type checker).
    r_kind: list[Any]
    r_lhs0: list[Any]
    r_lhs1: list[Any]
    r_rhs0: list[Any]
    r_rhs1: list[Any]
    r_rev: list[Any]
    r_weight: list[Any]
    cand_start: list[Any]
    cand_count: list[Any]
    rev_start: list[Any]
    rev_count: list[Any]
    cand_rule: list[Any]
    cand_side: list[Any]
    cand_cum: list[Any]
    cand_total: list[Any]
    rev_total: list[Any]
    label: list[Any]
    deg: list[Any]
    adj: list[Any]
    comp: list[Any]
    csize: list[Any]
    cseed: list[Any]
    cdecomp: list[Any]
    free_ids: list[Any]
    nsize: list[Any]
    qa: list[Any]
    qb: list[Any]
    mark: list[Any]
    lab_members: list[Any]
    lab_pos: list[Any]
    lab_n: list[Any]
    edge_count: list[Any]
    prop: list[Any]
    lab_rule_start: list[Any]
    lab_rules: list[Any]
    gsum: list[Any]
    gdirty: list[Any]
    n_groups: int
    prop_ready: int
    applied: list[Any]
    s_time: list[Any]
    s_max: list[Any]
    s_seeds: list[Any]
    s_hist: list[Any]
    n: int
    cap: int
    n_labels: int
    n_rules: int
    target_size: int
    nfree: int
    maxsize: int
    nseeds: int
    gen: int
    has_pending: int
    t: int
    fired: int
    check_comp: int
    sample_every: int
    next_sample: int
    nsamples: int
    sample_cap: int
    pending_t: float
    time: float
    sample_dt: float
    next_sample_time: float
    rng: list[int]

    def __init__(self, st: KernelState) -> None:
        d: dict[str, Any] = self.__dict__
        for name in self.ARRAYS:
            d[name] = getattr(st, name).tolist()
        for name in self.SCALARS:
            v = getattr(st, name)
            d[name] = float(v) if isinstance(v, (float, np.floating)) else int(v)
        self.rng = list(st.rng)

    def store(self, st: KernelState) -> None:
        for name in self.MUTABLE:
            arr = getattr(st, name)
            arr[:] = np.asarray(getattr(self, name), dtype=arr.dtype)
        for name in self.SCALARS:
            setattr(st, name, getattr(self, name))
        st.rng = list(self.rng)



def _below(s: _S, n: int) -> int:
    return int(next_double(s.rng) * float(n))


def _record(s: _S, at: float) -> None:
    k = s.nsamples
    s.nsamples += 1
    s.s_time[k] = at
    s.s_max[k] = s.maxsize
    s.s_seeds[k] = s.nseeds
    base = k * (s.n + 1)
    s.s_hist[base: base + s.n + 1] = s.nsize[: s.n + 1]


def _size_dec(s: _S, sz: int) -> None:
    s.nsize[sz] -= 1
    while s.maxsize > 1 and s.nsize[s.maxsize] == 0:
        s.maxsize -= 1


def _size_inc(s: _S, sz: int) -> None:
    s.nsize[sz] += 1
    if sz > s.maxsize:
        s.maxsize = sz


def _set_label(s: _S, m: int, lab: int, ssa: bool) -> None:
    old = s.label[m]
    if old == lab:
        return
    if ssa:
        L, n, ec = s.n_labels, s.n, s.edge_count
        for j in range(s.deg[m]):
            x = s.label[s.adj[m * s.cap + j]]
            ec[old * L + x] -= 1
            if x != old:
                ec[x * L + old] -= 1
            ec[lab * L + x] += 1
            if x != lab:
                ec[x * L + lab] += 1
        p = s.lab_pos[m]
        last = s.lab_members[old * n + s.lab_n[old] - 1]
        s.lab_members[old * n + p] = last
        s.lab_pos[last] = p
        s.lab_n[old] -= 1
        s.lab_members[lab * n + s.lab_n[lab]] = m
        s.lab_pos[m] = s.lab_n[lab]
        s.lab_n[lab] += 1
    s.label[m] = lab


def _edge_count_add(s: _S, a: int, b: int, d: int) -> None:
    L = s.n_labels
    x, y = s.label[a], s.label[b]
    s.edge_count[x * L + y] += d
    if x != y:
        s.edge_count[y * L + x] += d


def _add_edge(s: _S, a: int, b: int) -> None:
    s.adj[a * s.cap + s.deg[a]] = b
    s.deg[a] += 1
    s.adj[b * s.cap + s.deg[b]] = a
    s.deg[b] += 1


def _remove_half(s: _S, a: int, b: int) -> None:
    base = a * s.cap
    d = s.deg[a]
    for j in range(d):
        if s.adj[base + j] == b:
            s.adj[base + j] = s.adj[base + d - 1]
            break
    s.deg[a] = d - 1


def _merge(s: _S, x: int, y: int) -> int:
    cx, cy = s.comp[x], s.comp[y]
    sx, sy = s.csize[cx], s.csize[cy]
    keep, other = (cx, cy) if sx >= sy else (cy, cx)
    start = y if sx >= sy else x
    q = [start]
    s.comp[start] = keep
    head = 0
    while head < len(q):
        v = q[head]
        head += 1
        for j in range(s.deg[v]):
            w = s.adj[v * s.cap + j]
            if s.comp[w] != keep:
                s.comp[w] = keep
                q.append(w)
    if sx == 1 and sy == 1:
        s.cseed[keep] = 1
        s.nseeds += 1
    else:
        if s.cseed[keep] and s.cseed[other]:
            s.nseeds -= 1
        s.cseed[keep] = s.cseed[keep] | s.cseed[other]
    s.cdecomp[keep] = s.cdecomp[keep] | s.cdecomp[other]
    s.cseed[other] = 0
    s.cdecomp[other] = 0
    s.csize[other] = 0
    s.free_ids[s.nfree] = other
    s.nfree += 1
    s.csize[keep] = sx + sy
    _size_dec(s, sx)
    _size_dec(s, sy)
    _size_inc(s, sx + sy)
    return int(keep)


def _walk(s: _S, q: list[int], head: int, g: int) -> int:
    """Expand one module of a walk; returns the new head."""
    v = q[head]
    for j in range(s.deg[v]):
        w = s.adj[v * s.cap + j]
        if s.mark[w] != g:
            s.mark[w] = g
            q.append(w)
    return head + 1


def _split(s: _S, x: int, y: int) -> int:
    c = s.comp[x]
    total = s.csize[c]
    ga, gb = s.gen + 1, s.gen + 2
    s.gen += 2
    qa, qb = [x], [y]
    s.mark[x] = ga
    s.mark[y] = gb
    ha = hb = 0
    done_a = False
    while True:
        if ha < len(qa):
            ha = _walk(s, qa, ha, ga)
        else:
            done_a = True
            break
        if hb < len(qb):
            hb = _walk(s, qb, hb, gb)
        else:
            break
    sxp = len(qa) if done_a else total - len(qb)
    syp = total - sxp
    if sxp >= syp:
        if done_a:
            while hb < len(qb):
                hb = _walk(s, qb, hb, gb)
        q = qb
    else:
        if not done_a:
            while ha < len(qa):
                ha = _walk(s, qa, ha, ga)
        q = qa
    s.nfree -= 1
    nid = s.free_ids[s.nfree]
    for v in q:
        s.comp[v] = nid
    cnt = len(q)
    kept = total - cnt
    s.csize[c] = kept
    s.csize[nid] = cnt
    s.cseed[nid] = 0
    s.cdecomp[nid] = s.cdecomp[c] if cnt > 1 else 0
    if kept == 1:
        if s.cseed[c]:
            s.nseeds -= 1
        s.cseed[c] = 0
        s.cdecomp[c] = 0
    _size_dec(s, total)
    _size_inc(s, kept)
    _size_inc(s, cnt)
    if kept == s.target_size:
        return int(c)
    if cnt == s.target_size:
        return int(nid)
    return -1


def _apply(s: _S, r: int, x: int, y: int, ssa: bool) -> int:
    kind = s.r_kind[r]
    check = -1
    s.applied[r] += 1
    if kind == 0:
        if ssa:
            _set_label(s, x, s.r_rhs0[r], True)
            _set_label(s, y, s.r_rhs1[r], True)
            _add_edge(s, x, y)
            _edge_count_add(s, x, y, 1)
        else:
            s.label[x] = s.r_rhs0[r]
            s.label[y] = s.r_rhs1[r]
            _add_edge(s, x, y)
        keep = _merge(s, x, y)
        if s.csize[keep] == s.target_size:
            check = keep
    elif kind == 1:
        if ssa:
            _edge_count_add(s, x, y, -1)
        _remove_half(s, x, y)
        _remove_half(s, y, x)
        _set_label(s, x, s.r_rhs0[r], ssa)
        _set_label(s, y, s.r_rhs1[r], ssa)
        check = _split(s, x, y)
    else:
        if ssa:
            _set_label(s, x, s.r_rhs0[r], True)
            _set_label(s, y, s.r_rhs1[r], True)
        else:
            s.label[x] = s.r_rhs0[r]
            s.label[y] = s.r_rhs1[r]
    return check


def thesis_run(st: KernelState, stop: int) -> int:
    """Mirror of ``ggc_thesis_run``."""
    s = _S(st)
    try:
        return _thesis(s, stop)
    finally:
        s.store(st)


def _thesis(s: _S, stop: int) -> int:
    n = s.n
    while s.t < stop:
        if s.t == s.next_sample:
            if s.nsamples == s.sample_cap:
                return RC_BUFFER
            _record(s, float(s.t) / float(n))
            s.next_sample += s.sample_every
        s.t += 1
        m = _below(s, n)
        lab = s.label[m]
        cm = s.comp[m]
        if s.cdecomp[cm]:
            start, count, total = s.rev_start[lab], s.rev_count[lab], s.rev_total[lab]
        else:
            start, count, total = s.cand_start[lab], s.cand_count[lab], s.cand_total[lab]
        if count == 0:
            continue
        u = next_double(s.rng) * total
        i, end = start, start + count - 1
        while i < end and not (u < s.cand_cum[i]):
            i += 1
        r = s.cand_rule[i]
        side = s.cand_side[i]
        want = s.r_lhs1[r] if side == 0 else s.r_lhs0[r]
        if s.r_kind[r] == 0:
            k = _below(s, n - 1)
            o = k + 1 if k >= m else k
            if s.label[o] != want or s.comp[o] == cm:
                continue
            if not s.r_rev[r] and s.cdecomp[s.comp[o]]:
                continue
        else:
            d = s.deg[m]
            if d == 0:
                continue
            o = s.adj[m * s.cap + _below(s, d)]
            if s.label[o] != want:
                continue
        check = _apply(s, r, m, o, False) if side == 0 else _apply(s, r, o, m, False)
        if check >= 0:
            s.check_comp = check
            return RC_CHECK
    return RC_STOP


def _pair_count(s: _S, r: int) -> float:
    a, b = s.r_lhs0[r], s.r_lhs1[r]
    if s.r_kind[r] == 0:
        na = float(s.lab_n[a])
        if a == b:
            return na * (na - 1.0) * 0.5
        return na * float(s.lab_n[b])
    return float(s.edge_count[a * s.n_labels + b])


def _group_sum(s: _S, g: int) -> None:
    lo = g * GROUP
    hi = min(lo + GROUP, s.n_rules)
    acc = 0.0
    for r in range(lo, hi):
        acc += s.prop[r]
    s.gsum[g] = acc


def _touch_label(s: _S, lab: int) -> None:
    for i in range(s.lab_rule_start[lab], s.lab_rule_start[lab + 1]):
        r = s.lab_rules[i]
        a = s.r_weight[r] * _pair_count(s, r)
        if a != s.prop[r]:
            s.prop[r] = a
            s.gdirty[r // GROUP] = 1


def _refresh(s: _S, l1: int, l2: int, l3: int, l4: int) -> None:
    _touch_label(s, l1)
    if l2 != l1:
        _touch_label(s, l2)
    if l3 != l1 and l3 != l2:
        _touch_label(s, l3)
    if l4 != l1 and l4 != l2 and l4 != l3:
        _touch_label(s, l4)
    for g in range(s.n_groups):
        if s.gdirty[g]:
            _group_sum(s, g)
            s.gdirty[g] = 0


def ssa_run(st: KernelState, stop_time: float, max_events: int) -> int:
    """Mirror of ``ggc_ssa_run``."""
    s = _S(st)
    try:
        return _ssa(s, stop_time, max_events)
    finally:
        s.store(st)


def _ssa(s: _S, stop_time: float, max_events: int) -> int:
    R, G = s.n_rules, s.n_groups
    n = s.n
    if not s.prop_ready:
        for r in range(R):
            s.prop[r] = s.r_weight[r] * _pair_count(s, r)
        for g in range(G):
            _group_sum(s, g)
        s.prop_ready = 1
    while True:
        total = 0.0
        for g in range(G):
            total += s.gsum[g]
        if s.has_pending:
            tnext = s.pending_t
            s.has_pending = 0
        else:
            tnext = s.time + (-math.log(1.0 - next_double(s.rng)) / total if total > 0.0 else math.inf)
        while s.next_sample_time <= tnext and s.next_sample_time <= stop_time:
            if s.nsamples == s.sample_cap:
                s.pending_t = tnext
                s.has_pending = 1
                return RC_BUFFER
            _record(s, s.next_sample_time)
            s.next_sample_time += s.sample_dt
        if tnext > stop_time or s.t >= max_events:
            s.pending_t = tnext
            s.has_pending = 1
            if tnext > stop_time:
                s.time = stop_time
            return RC_STOP
        s.time = tnext
        s.t += 1
        u = next_double(s.rng) * total
        g = 0
        while g < G - 1 and not (u < s.gsum[g]):
            u -= s.gsum[g]
            g += 1
        r = g * GROUP
        rend = min(g * GROUP + GROUP, R) - 1
        while r < rend and not (u < s.prop[r]):
            u -= s.prop[r]
            r += 1
        if not (s.prop[r] > 0.0):
            continue
        a, b = s.r_lhs0[r], s.r_lhs1[r]
        if s.r_kind[r] == 0:
            na = s.lab_n[a]
            x = s.lab_members[a * n + _below(s, na)]
            if a == b:
                k = _below(s, na - 1)
                if k >= s.lab_pos[x]:
                    k += 1
                y = s.lab_members[b * n + k]
            else:
                y = s.lab_members[b * n + _below(s, s.lab_n[b])]
            if s.comp[x] == s.comp[y]:
                continue
        else:
            matches = s.edge_count[a * s.n_labels + b] * (2 if a == b else 1)
            k = _below(s, matches)
            x = y = -1
            for i in range(s.lab_n[a]):
                v = s.lab_members[a * n + i]
                for j in range(s.deg[v]):
                    w = s.adj[v * s.cap + j]
                    if s.label[w] == b:
                        if k == 0:
                            x, y = v, w
                            break
                        k -= 1
                if x >= 0:
                    break
        if not s.r_rev[r] and (s.cdecomp[s.comp[x]] or s.cdecomp[s.comp[y]]):
            continue
        s.fired += 1
        ox, oy = s.label[x], s.label[y]
        check = _apply(s, r, x, y, True)
        _refresh(s, ox, oy, s.label[x], s.label[y])
        if check >= 0:
            s.check_comp = check
            return RC_CHECK
