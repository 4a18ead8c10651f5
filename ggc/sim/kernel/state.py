"""The mutable configuration the kernels work on, as numpy arrays, with the generator's state.

One :class:`KernelState` holds everything a trial needs (model tables, configuration,
component ids, sample buffers, generator state). The C kernel sees it as the ``State`` struct of
``_kernel.c`` (field for field, in this order); the Python kernel reads and writes the same
arrays. Component ids: every module is in exactly one component; ids are recycled through a
free list, so at most ``n`` are ever in use.
"""

from __future__ import annotations

import numpy as np

from ggc.sim.kernel.rng import next_double, seed_rng
from ggc.sim.model import SimModel

__all__ = ["FIELDS", "KernelState", "GROUP", "RC_STOP", "RC_CHECK", "RC_BUFFER"]

#: What a kernel run returns (``RC_*`` in _kernel.c): it reached its stop point, it found a
#: component of the target's size (``check_comp``; the caller decides isomorphism), or its
#: sample buffer is full (the caller thins it and runs again).
RC_STOP, RC_CHECK, RC_BUFFER = 0, 1, 2

#: Rules per propensity group in the SSA kernel (``GROUP`` in _kernel.c).
GROUP = 8

#: (name, kind) in the C struct's order. Kinds: i64 scalar, f64 scalar, rng (uint64[4]),
#: and array element types i32/f64/i64.
FIELDS: tuple[tuple[str, str], ...] = (
    ("n", "i64"), ("cap", "i64"), ("n_labels", "i64"), ("n_rules", "i64"), ("target_size", "i64"),
    ("r_kind", "*i32"), ("r_lhs0", "*i32"), ("r_lhs1", "*i32"), ("r_rhs0", "*i32"), ("r_rhs1", "*i32"),
    ("r_rev", "*i32"), ("r_weight", "*f64"),
    ("cand_start", "*i32"), ("cand_count", "*i32"), ("rev_start", "*i32"), ("rev_count", "*i32"),
    ("cand_rule", "*i32"), ("cand_side", "*i32"),
    ("cand_cum", "*f64"), ("cand_total", "*f64"), ("rev_total", "*f64"),
    ("label", "*i32"), ("deg", "*i32"), ("adj", "*i32"), ("comp", "*i32"),
    ("csize", "*i32"), ("cseed", "*i32"), ("cdecomp", "*i32"),
    ("free_ids", "*i32"), ("nfree", "i64"),
    ("nsize", "*i32"), ("maxsize", "i64"), ("nseeds", "i64"),
    ("qa", "*i32"), ("qb", "*i32"), ("mark", "*i32"), ("gen", "i64"),
    ("lab_members", "*i32"), ("lab_pos", "*i32"), ("lab_n", "*i32"),
    ("edge_count", "*i64"), ("prop", "*f64"),
    ("lab_rule_start", "*i32"), ("lab_rules", "*i32"), ("gsum", "*f64"), ("n_groups", "i64"),
    ("gdirty", "*i32"), ("prop_ready", "i64"),
    ("rng", "rng"),
    ("pending_t", "f64"), ("has_pending", "i64"),
    ("t", "i64"), ("time", "f64"), ("fired", "i64"), ("applied", "*i64"), ("check_comp", "i64"),
    ("sample_every", "i64"), ("next_sample", "i64"),
    ("sample_dt", "f64"), ("next_sample_time", "f64"),
    ("nsamples", "i64"), ("sample_cap", "i64"),
    ("s_time", "*f64"), ("s_max", "*i32"), ("s_seeds", "*i32"), ("s_hist", "*i32"),
)

_MODEL_ARRAYS = ("r_kind", "r_lhs0", "r_lhs1", "r_rhs0", "r_rhs1", "r_weight", "cand_start",
                 "cand_count", "rev_start", "rev_count", "cand_rule", "cand_side", "cand_cum",
                 "cand_total", "rev_total", "lab_rule_start", "lab_rules")


class KernelState:
    """All arrays and scalars of one trial. Attributes are named as in :data:`FIELDS`."""

    @staticmethod
    def bytes_needed(n: int) -> int:
        """About how many bytes the arrays of a trial with ``n`` modules take: the adjacency
        rows (``n`` × ``n - 1`` int32: a module may dock every other) and about 60 per module."""
        return 4 * n * max(1, n - 1) + 64 * n

    def __init__(self, model: SimModel, n: int, seed: int, sample_cap: int = 512) -> None:
        i32, i64, f64 = np.int32, np.int64, np.float64
        L = model.n_labels
        self.model = model
        self.n = n
        self.cap = max(1, n - 1)
        self.n_labels = L
        self.n_rules = model.n_rules
        self.target_size = model.target_size
        for name in _MODEL_ARRAYS:
            setattr(self, name, np.ascontiguousarray(getattr(model, name)))
        self.r_rev = np.ascontiguousarray(model.r_reversal)
        self.label = np.full(n, model.free, dtype=i32)
        self.deg = np.zeros(n, dtype=i32)
        self.adj = np.full(n * self.cap, -1, dtype=i32)
        self.comp = np.arange(n, dtype=i32)
        self.csize = np.ones(n, dtype=i32)
        self.cseed = np.zeros(n, dtype=i32)
        self.cdecomp = np.zeros(n, dtype=i32)
        self.free_ids = np.zeros(n, dtype=i32)
        self.nfree = 0
        self.nsize = np.zeros(n + 1, dtype=i32)
        self.nsize[1] = n
        self.maxsize = 1
        self.nseeds = 0
        self.qa = np.zeros(n, dtype=i32)
        self.qb = np.zeros(n, dtype=i32)
        self.mark = np.zeros(n, dtype=i32)
        self.gen = 0
        self.lab_members = np.zeros(L * n, dtype=i32)
        self.lab_members[model.free * n: model.free * n + n] = np.arange(n, dtype=i32)
        self.lab_pos = np.arange(n, dtype=i32)
        self.lab_n = np.zeros(L, dtype=i32)
        self.lab_n[model.free] = n
        self.edge_count = np.zeros(L * L, dtype=i64)
        self.prop = np.zeros(max(1, model.n_rules), dtype=f64)
        self.n_groups = (model.n_rules + GROUP - 1) // GROUP
        self.gsum = np.zeros(max(1, self.n_groups), dtype=f64)
        self.gdirty = np.zeros(max(1, self.n_groups), dtype=i32)
        self.prop_ready = 0
        self.rng = seed_rng(seed)
        self.pending_t = 0.0
        self.has_pending = 0
        self.t = 0
        self.time = 0.0
        self.fired = 0
        self.applied = np.zeros(max(1, model.n_rules), dtype=i64)
        self.check_comp = -1
        self.sample_every = n
        self.next_sample = 0
        self.sample_dt = 0.0
        self.next_sample_time = 0.0
        self.nsamples = 0
        self.sample_cap = sample_cap
        self.s_time = np.zeros(sample_cap, dtype=f64)
        self.s_max = np.zeros(sample_cap, dtype=i32)
        self.s_seeds = np.zeros(sample_cap, dtype=i32)
        self.s_hist = np.zeros(sample_cap * (n + 1), dtype=i32)

    # -- helpers the Python side of a trial uses -------------------------------------------
    def thin_samples(self) -> None:
        """Keep every other sample and double the interval (the buffer was full)."""
        k = self.nsamples
        keep = list(range(0, k, 2))
        n1 = self.n + 1
        hist = self.s_hist[: k * n1].reshape(k, n1)[keep].copy()
        self.s_time[: len(keep)] = self.s_time[keep]
        self.s_max[: len(keep)] = self.s_max[keep]
        self.s_seeds[: len(keep)] = self.s_seeds[keep]
        self.s_hist[: len(keep) * n1] = hist.reshape(-1)
        self.nsamples = len(keep)
        self.sample_every *= 2
        self.sample_dt *= 2.0

    def component_members(self, cid: int) -> tuple[list[int], list[tuple[int, int]]]:
        """The modules and edges of component ``cid``."""
        comp = self.comp
        members = [int(m) for m in np.nonzero(comp == cid)[0]]
        edges = []
        cap = self.cap
        for m in members:
            for j in range(int(self.deg[m])):
                w = int(self.adj[m * cap + j])
                if m < w:
                    edges.append((m, w))
        return members, edges

    def next_double(self) -> float:
        """One draw from the trial's generator (shared with the kernel)."""
        return next_double(self.rng)
