/* ggc simulation kernels: the thesis scheduler (docs/semantics.md §4) and a network-free Gillespie
 * SSA, both with the ASA restriction on decomposing structures (§5).
 *
 * Built at first use by ggc/sim/kernel/native.py with the system C compiler and loaded with
 * ctypes. ggc/sim/kernel/pykernel.py is a line-by-line transcription in Python: both must give
 * identical results for the same seed, so every random draw, every floating-point operation and
 * every loop order below has its twin there. Compile with -ffp-contract=off (no fused
 * multiply-add).
 *
 * The kernels run until a stop point (attempt/time limit, next broadcast), a completion
 * candidate (a component whose size equals the target's: Python decides isomorphism), or a
 * full sample buffer (Python thins it and doubles the interval), and return a code.
 */
#include <stdint.h>
#include <math.h>

#define RC_STOP 0
#define RC_CHECK 1
#define RC_BUFFER 2

typedef struct {
    /* sizes */
    int64_t n, cap, n_labels, n_rules, target_size;
    /* model (read only) */
    int32_t *r_kind, *r_lhs0, *r_lhs1, *r_rhs0, *r_rhs1, *r_rev;
    double *r_weight;
    int32_t *cand_start, *cand_count, *rev_start, *rev_count, *cand_rule, *cand_side;
    double *cand_cum, *cand_total, *rev_total;
    /* configuration */
    int32_t *label, *deg, *adj, *comp;
    int32_t *csize; int32_t *cseed; int32_t *cdecomp;
    int32_t *free_ids; int64_t nfree;
    int32_t *nsize; int64_t maxsize, nseeds;
    /* scratch for splitting */
    int32_t *qa, *qb, *mark; int64_t gen;
    /* ssa bookkeeping */
    int32_t *lab_members, *lab_pos, *lab_n;  /* lab_members: n_labels x n */
    int64_t *edge_count;                      /* n_labels x n_labels, symmetric */
    double *prop;                             /* per rule */
    int32_t *lab_rule_start, *lab_rules;      /* rules whose lhs holds a label (CSR, n_labels+1) */
    double *gsum; int64_t n_groups;           /* propensity sums of groups of GROUP rules */
    int32_t *gdirty; int64_t prop_ready;
    /* rng */
    uint64_t rng[4];
    /* ssa: the next event time drawn before a return, reused on resume */
    double pending_t; int64_t has_pending;
    /* clocks */
    int64_t t;            /* attempts (thesis) or events incl. null events (ssa) */
    double time;          /* ssa time */
    int64_t fired;        /* ssa: events that changed the configuration */
    int64_t *applied;     /* per rule */
    int64_t check_comp;
    /* sampling */
    int64_t sample_every, next_sample;
    double sample_dt, next_sample_time;
    int64_t nsamples, sample_cap;
    double *s_time; int32_t *s_max, *s_seeds, *s_hist;  /* s_hist: sample_cap x (n+1) */
} State;

/* xoshiro256** (Blackman & Vigna). */
static inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
static inline uint64_t next_u64(State *s) {
    uint64_t *r = s->rng;
    uint64_t result = rotl(r[1] * 5, 7) * 9;
    uint64_t t = r[1] << 17;
    r[2] ^= r[0]; r[3] ^= r[1]; r[1] ^= r[2]; r[0] ^= r[3];
    r[2] ^= t; r[3] = rotl(r[3], 45);
    return result;
}
static inline double next_double(State *s) { return (double)(next_u64(s) >> 11) * 0x1.0p-53; }
static inline int64_t next_below(State *s, int64_t n) { return (int64_t)(next_double(s) * (double)n); }

/* ---- sampling --------------------------------------------------------------------------- */
static void record(State *s, double at) {
    int64_t k = s->nsamples++;
    s->s_time[k] = at;
    s->s_max[k] = (int32_t)s->maxsize;
    s->s_seeds[k] = (int32_t)s->nseeds;
    int32_t *h = s->s_hist + k * (s->n + 1);
    for (int64_t i = 0; i <= s->n; i++) h[i] = s->nsize[i];
}

/* ---- component bookkeeping ---------------------------------------------------------------- */
static void size_dec(State *s, int64_t sz) {
    s->nsize[sz]--;
    while (s->maxsize > 1 && s->nsize[s->maxsize] == 0) s->maxsize--;
}
static void size_inc(State *s, int64_t sz) {
    s->nsize[sz]++;
    if (sz > s->maxsize) s->maxsize = sz;
}

static void set_label(State *s, int32_t m, int32_t lab, int ssa) {
    int32_t old = s->label[m];
    if (old == lab) return;
    if (ssa) {
        int64_t L = s->n_labels, n = s->n;
        /* incident edges move from (old, x) to (lab, x) */
        for (int32_t j = 0; j < s->deg[m]; j++) {
            int32_t x = s->label[s->adj[m * s->cap + j]];
            s->edge_count[old * L + x]--; if (x != old) s->edge_count[x * L + old]--;
            s->edge_count[lab * L + x]++; if (x != lab) s->edge_count[x * L + lab]++;
        }
        /* member lists: swap-remove from old, append to new */
        int32_t p = s->lab_pos[m];
        int32_t last = s->lab_members[old * n + s->lab_n[old] - 1];
        s->lab_members[old * n + p] = last; s->lab_pos[last] = p; s->lab_n[old]--;
        s->lab_members[lab * n + s->lab_n[lab]] = m; s->lab_pos[m] = s->lab_n[lab]; s->lab_n[lab]++;
    }
    s->label[m] = lab;
}

static void edge_count_add(State *s, int32_t a, int32_t b, int64_t d) {
    int64_t L = s->n_labels;
    int32_t x = s->label[a], y = s->label[b];
    s->edge_count[x * L + y] += d; if (x != y) s->edge_count[y * L + x] += d;
}

static void add_edge(State *s, int32_t a, int32_t b) {
    s->adj[a * s->cap + s->deg[a]++] = b;
    s->adj[b * s->cap + s->deg[b]++] = a;
}
static void remove_half(State *s, int32_t a, int32_t b) {
    int32_t *row = s->adj + a * s->cap;
    int32_t d = s->deg[a];
    for (int32_t j = 0; j < d; j++) if (row[j] == b) { row[j] = row[d - 1]; break; }
    s->deg[a] = d - 1;
}

/* Join the components of x (rule side 0) and y (side 1); the larger keeps its id (tie: x's). */
static int64_t merge(State *s, int32_t x, int32_t y) {
    int32_t cx = s->comp[x], cy = s->comp[y];
    int64_t sx = s->csize[cx], sy = s->csize[cy];
    int32_t keep = sx >= sy ? cx : cy, other = sx >= sy ? cy : cx;
    int32_t start = sx >= sy ? y : x;
    /* relabel the other side (before the new edge exists, so the walk stays inside it) */
    int32_t *q = s->qa; int64_t head = 0, tail = 0;
    q[tail++] = start; s->comp[start] = keep;
    while (head < tail) {
        int32_t v = q[head++];
        for (int32_t j = 0; j < s->deg[v]; j++) {
            int32_t w = s->adj[v * s->cap + j];
            if (s->comp[w] != keep) { s->comp[w] = keep; q[tail++] = w; }
        }
    }
    if (sx == 1 && sy == 1) { s->cseed[keep] = 1; s->nseeds++; }
    else {
        if (s->cseed[keep] && s->cseed[other]) s->nseeds--;
        s->cseed[keep] = s->cseed[keep] | s->cseed[other];
    }
    s->cdecomp[keep] = s->cdecomp[keep] | s->cdecomp[other];
    s->cseed[other] = 0; s->cdecomp[other] = 0; s->csize[other] = 0;
    s->free_ids[s->nfree++] = other;
    s->csize[keep] = (int32_t)(sx + sy);
    size_dec(s, sx); size_dec(s, sy); size_inc(s, sx + sy);
    return keep;
}

/* After removing edge x-y: split. The larger part keeps the id (tie: x's part); returns the
 * id of a part whose size equals the target's, or -1. */
static int64_t split(State *s, int32_t x, int32_t y) {
    int32_t c = s->comp[x];
    int64_t total = s->csize[c];
    int32_t *qa = s->qa, *qb = s->qb, *mark = s->mark;
    int32_t ga = (int32_t)(s->gen + 1), gb = (int32_t)(s->gen + 2);
    s->gen += 2;
    int64_t ha = 0, ta = 0, hb = 0, tb = 0;
    qa[ta++] = x; mark[x] = ga; qb[tb++] = y; mark[y] = gb;
    int done_a = 0;
    /* interleaved walks: the first to finish is a whole part */
    for (;;) {
        if (ha < ta) {
            int32_t v = qa[ha++];
            for (int32_t j = 0; j < s->deg[v]; j++) {
                int32_t w = s->adj[v * s->cap + j];
                if (mark[w] != ga) { mark[w] = ga; qa[ta++] = w; }
            }
        } else { done_a = 1; break; }
        if (hb < tb) {
            int32_t v = qb[hb++];
            for (int32_t j = 0; j < s->deg[v]; j++) {
                int32_t w = s->adj[v * s->cap + j];
                if (mark[w] != gb) { mark[w] = gb; qb[tb++] = w; }
            }
        } else { break; }
    }
    int64_t sxp = done_a ? ta : total - tb;
    int64_t syp = total - sxp;
    int relabel_y = sxp >= syp;
    int32_t *q; int64_t cnt;
    if (relabel_y) {
        if (done_a) { /* finish y's walk */
            while (hb < tb) {
                int32_t v = qb[hb++];
                for (int32_t j = 0; j < s->deg[v]; j++) {
                    int32_t w = s->adj[v * s->cap + j];
                    if (mark[w] != gb) { mark[w] = gb; qb[tb++] = w; }
                }
            }
        }
        q = qb; cnt = tb;
    } else {
        if (!done_a) {
            while (ha < ta) {
                int32_t v = qa[ha++];
                for (int32_t j = 0; j < s->deg[v]; j++) {
                    int32_t w = s->adj[v * s->cap + j];
                    if (mark[w] != ga) { mark[w] = ga; qa[ta++] = w; }
                }
            }
        }
        q = qa; cnt = ta;
    }
    int32_t nid = s->free_ids[--s->nfree];
    for (int64_t i = 0; i < cnt; i++) s->comp[q[i]] = nid;
    int64_t kept = total - cnt;
    s->csize[c] = (int32_t)kept; s->csize[nid] = (int32_t)cnt;
    s->cseed[nid] = 0;
    s->cdecomp[nid] = cnt > 1 ? s->cdecomp[c] : 0;
    if (kept == 1) {
        if (s->cseed[c]) s->nseeds--;
        s->cseed[c] = 0; s->cdecomp[c] = 0;
    }
    size_dec(s, total); size_inc(s, kept); size_inc(s, cnt);
    if (kept == s->target_size) return c;
    if (cnt == s->target_size) return nid;
    return -1;
}

/* Apply rule r with module x on side 0 and y on side 1. Returns a comp id to check or -1. */
static int64_t apply(State *s, int64_t r, int32_t x, int32_t y, int ssa) {
    int32_t kind = s->r_kind[r];
    int64_t check = -1;
    s->applied[r]++;
    if (kind == 0) {
        if (ssa) { /* new labels first, then the edge is counted with them */
            set_label(s, x, s->r_rhs0[r], 1); set_label(s, y, s->r_rhs1[r], 1);
            add_edge(s, x, y); edge_count_add(s, x, y, 1);
        } else {
            s->label[x] = s->r_rhs0[r]; s->label[y] = s->r_rhs1[r];
            add_edge(s, x, y);
        }
        int64_t keep = merge(s, x, y);
        if (s->csize[keep] == s->target_size) check = keep;
    } else if (kind == 1) {
        if (ssa) edge_count_add(s, x, y, -1);
        remove_half(s, x, y); remove_half(s, y, x);
        set_label(s, x, s->r_rhs0[r], ssa); set_label(s, y, s->r_rhs1[r], ssa);
        check = split(s, x, y);
    } else {
        if (ssa) {
            /* the x-y edge is re-counted by set_label through both endpoints */
            set_label(s, x, s->r_rhs0[r], 1); set_label(s, y, s->r_rhs1[r], 1);
        } else {
            s->label[x] = s->r_rhs0[r]; s->label[y] = s->r_rhs1[r];
        }
    }
    return check;
}

/* ---- the thesis scheduler (docs/semantics.md §4) ---------------------------------------------- */
int ggc_thesis_run(State *s, int64_t stop) {
    const int64_t n = s->n;
    while (s->t < stop) {
        if (s->t == s->next_sample) {
            if (s->nsamples == s->sample_cap) return RC_BUFFER;
            record(s, (double)s->t / (double)n);
            s->next_sample += s->sample_every;
        }
        s->t++;
        /* 1. a module uniformly at random */
        int32_t m = (int32_t)next_below(s, n);
        int32_t lab = s->label[m];
        int32_t cm = s->comp[m];
        int decomp = s->cdecomp[cm];
        int64_t start, count; double total;
        if (decomp) { start = s->rev_start[lab]; count = s->rev_count[lab]; total = s->rev_total[lab]; }
        else { start = s->cand_start[lab]; count = s->cand_count[lab]; total = s->cand_total[lab]; }
        if (count == 0) continue;
        /* 2-3. a rule containing µ(m), proportional to weight */
        double u = next_double(s) * total;
        int64_t i = start, end = start + count - 1;
        while (i < end && !(u < s->cand_cum[i])) i++;
        int64_t r = s->cand_rule[i];
        int side = s->cand_side[i];
        int32_t want = side == 0 ? s->r_lhs1[r] : s->r_lhs0[r];
        int32_t o;
        if (s->r_kind[r] == 0) {
            /* 4. construct: another module uniformly at random */
            int64_t k = next_below(s, n - 1);
            o = (int32_t)(k >= m ? k + 1 : k);
            if (s->label[o] != want) continue;
            if (s->comp[o] == cm) continue;
            if (!s->r_rev[r] && s->cdecomp[s->comp[o]]) continue;
        } else {
            /* 5. destroy / communicate: a connected neighbour uniformly at random */
            int32_t d = s->deg[m];
            if (d == 0) continue;
            o = s->adj[m * s->cap + next_below(s, d)];
            if (s->label[o] != want) continue;
        }
        int64_t check = side == 0 ? apply(s, r, m, o, 0) : apply(s, r, o, m, 0);
        if (check >= 0) { s->check_comp = check; return RC_CHECK; }
    }
    return RC_STOP;
}

/* ---- network-free Gillespie SSA ------------------------------------------------------------ */
static double pair_count(State *s, int64_t r) {
    int32_t a = s->r_lhs0[r], b = s->r_lhs1[r];
    if (s->r_kind[r] == 0) {
        double na = (double)s->lab_n[a];
        if (a == b) return na * (na - 1.0) * 0.5;
        return na * (double)s->lab_n[b];
    }
    return (double)s->edge_count[a * s->n_labels + b];
}

#define GROUP 8

static void group_sum(State *s, int64_t g) {
    int64_t lo = g * GROUP, hi = lo + GROUP < s->n_rules ? lo + GROUP : s->n_rules;
    double acc = 0.0;
    for (int64_t r = lo; r < hi; r++) acc += s->prop[r];
    s->gsum[g] = acc;
}

/* Recompute the propensities of the rules that mention label lab; mark their groups. */
static void touch_label(State *s, int32_t lab) {
    for (int32_t i = s->lab_rule_start[lab]; i < s->lab_rule_start[lab + 1]; i++) {
        int32_t r = s->lab_rules[i];
        double a = s->r_weight[r] * pair_count(s, r);
        if (a != s->prop[r]) { s->prop[r] = a; s->gdirty[r / GROUP] = 1; }
    }
}

static void refresh(State *s, int32_t l1, int32_t l2, int32_t l3, int32_t l4) {
    touch_label(s, l1);
    if (l2 != l1) touch_label(s, l2);
    if (l3 != l1 && l3 != l2) touch_label(s, l3);
    if (l4 != l1 && l4 != l2 && l4 != l3) touch_label(s, l4);
    for (int64_t g = 0; g < s->n_groups; g++) if (s->gdirty[g]) { group_sum(s, g); s->gdirty[g] = 0; }
}

int ggc_ssa_run(State *s, double stop_time, int64_t max_events) {
    const int64_t R = s->n_rules, G = s->n_groups;
    if (!s->prop_ready) {
        for (int64_t r = 0; r < R; r++) s->prop[r] = s->r_weight[r] * pair_count(s, r);
        for (int64_t g = 0; g < G; g++) group_sum(s, g);
        s->prop_ready = 1;
    }
    for (;;) {
        double total = 0.0;
        for (int64_t g = 0; g < G; g++) total += s->gsum[g];
        double tnext;
        if (s->has_pending) { tnext = s->pending_t; s->has_pending = 0; }
        else tnext = s->time + (total > 0.0 ? -log(1.0 - next_double(s)) / total : INFINITY);
        while (s->next_sample_time <= tnext && s->next_sample_time <= stop_time) {
            if (s->nsamples == s->sample_cap) { s->pending_t = tnext; s->has_pending = 1; return RC_BUFFER; }
            record(s, s->next_sample_time);
            s->next_sample_time += s->sample_dt;
        }
        if (tnext > stop_time || s->t >= max_events) {
            /* keep the drawn event time: the total rate does not depend on what Python does at a
             * stop (a broadcast only sets decomposition flags, handled by rejection), so by
             * memorylessness the pending time stays exact */
            s->pending_t = tnext; s->has_pending = 1;
            if (tnext > stop_time) s->time = stop_time;
            return RC_STOP;
        }
        s->time = tnext;
        s->t++;
        double u = next_double(s) * total;
        int64_t g = 0;
        while (g < G - 1 && !(u < s->gsum[g])) { u -= s->gsum[g]; g++; }
        int64_t r = g * GROUP, rend = (g * GROUP + GROUP < R ? g * GROUP + GROUP : R) - 1;
        while (r < rend && !(u < s->prop[r])) { u -= s->prop[r]; r++; }
        if (!(s->prop[r] > 0.0)) continue;  /* rounding at a boundary: a null event */
        int32_t a = s->r_lhs0[r], b = s->r_lhs1[r];
        int32_t x, y;
        int64_t n = s->n;
        if (s->r_kind[r] == 0) {
            int64_t na = s->lab_n[a];
            x = s->lab_members[a * n + next_below(s, na)];
            if (a == b) {
                int64_t k = next_below(s, na - 1);
                if (k >= s->lab_pos[x]) k++;
                y = s->lab_members[b * n + k];
            } else {
                y = s->lab_members[b * n + next_below(s, s->lab_n[b])];
            }
            if (s->comp[x] == s->comp[y]) continue;  /* same component: a null event */
        } else {
            int64_t matches = s->edge_count[a * s->n_labels + b] * (a == b ? 2 : 1);
            int64_t k = next_below(s, matches);
            x = -1; y = -1;
            int64_t na = s->lab_n[a];
            for (int64_t i = 0; i < na && x < 0; i++) {
                int32_t v = s->lab_members[a * n + i];
                for (int32_t j = 0; j < s->deg[v]; j++) {
                    int32_t w = s->adj[v * s->cap + j];
                    if (s->label[w] == b) { if (k == 0) { x = v; y = w; break; } k--; }
                }
            }
        }
        if (!s->r_rev[r] && (s->cdecomp[s->comp[x]] || s->cdecomp[s->comp[y]])) continue;  /* §5 */
        s->fired++;
        int32_t ox = s->label[x], oy = s->label[y];
        int64_t check = apply(s, r, x, y, 1);
        refresh(s, ox, oy, s->label[x], s->label[y]);
        if (check >= 0) { s->check_comp = check; return RC_CHECK; }
    }
}
