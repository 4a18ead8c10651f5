/* The firmware world's per-step work in C (ggc.sim.kinematic.native_world): the HAL's inputs
 * (pose, contacts, latches, the camera), the connectors, the outboxes, motion (drive commands,
 * goto with its path plan, align, line-up, slide-clear, progress), move rejection, message
 * delivery and the invariant checks, for every module in a few calls per step.
 *
 * Every function does what the Python methods of ggc/sim/kinematic/swarm.py do, with the same
 * IEEE double operations in the same order, so that the two give identical results: the
 * constants come from Python (gw_params), neighbour queries go through a uniform grid (whose
 * candidates every caller filters with the exact test of the scan it replaces), and where a
 * result depends on the order of candidates the grid's order (ascending module) is the scan's.
 * Transcendental functions are libm's on both sides (the Python methods call math.atan2,
 * math.cos and math.sin where numpy's vector code could differ in the last bit; numpy's hypot
 * is libm's); the random numbers come from Python (numpy's generator, drawn in the order the
 * Python methods draw them).
 *
 * The HAL records are read and written through the byte offsets of their fields (gw_hal), which
 * the caller reads from the controller's numpy dtypes by name.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.141592653589793

/* Drive modes and statuses (the HAL's numbers, passed in gw_params). */
typedef struct {
    double side, dt, speed, turn_rate;
    /* collision.py */
    double r_disc, near, eps, disc_disc, disc_box, box_box;
    /* planning.py */
    double plan_h, plan_margin, plan_reach, plan_clear2, lookahead;
    /* swarm.py */
    double plan_around, approach_tol, touch_tol, align_tol, approach_offset, approach_step,
        approach_far_tol, line_half, line_beside, goto_stuck, leave_dist, leave_stuck;
    int64_t replan_blocked, patch;
    int64_t stop, wander, hold, go, leave, busy, done, failed;
    /* the camera */
    double sensor_range, fov_half;
    int64_t seen_max, occlusion;
    /* the corridor line-up and the growing plan window (drive.py, planning.py) */
    double plan_widest, line_far;
    int64_t line_k, line_legs, line_tries;
} gw_params;

/* The world's arrays (numpy's, owned by Python; bool arrays are bytes). */
typedef struct {
    int64_t n;
    double *pos, *th;
    uint8_t *box, *alive;
    int64_t *link;
    double *npos, *nth;
    uint8_t *nbox;
    int64_t *d_mode, *d_status, *d_o, *d_phase, *d_blocked, *d_from, *d_dir, *d_port;
    double *d_goal, *d_stuck, *d_slid, *d_reach;
    uint8_t *bounced;
    /* the corridor line-up's further legs (n x (line_legs - 1), row-major) */
    int64_t *d_bends, *d_leg, *d_bend_dir;
    double *d_bend_len;
} gw_arrays;

typedef struct {
    double *dist; /* nx * ny, row-major (x major), NULL: no plan */
    int64_t nx, ny;
    double base[2], goal[2];
} gw_plan;

/* A uniform grid of cell side h over [0, side]^2 (points outside fall in the border cells);
 * saved: a copy of the positions it was built from (grid_of). */
typedef struct {
    double h, inv, side;
    int64_t g, cap, cells_cap, saved_n;
    int64_t *start, *items, *cell;
    double *saved;
} gw_grid;

typedef struct {
    int64_t n;
    gw_plan *plans;
    gw_grid old, moved, radio;
    int64_t *buf, buf_cap;
    uint8_t *flag, *mark;
    int64_t *rev; /* n: the moves one round of the rejection reverted */
} gw_ctx;

static int64_t clampi(int64_t v, int64_t lo, int64_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* numpy's float remainder (npy_divmod): the sign of the divisor. */
static double pymod(double a, double b) {
    if (b > 0.0 && a > 0.0 && a < b) return a; /* fmod's result, without the call */
    double m = fmod(a, b);
    if (m != 0.0) {
        if ((b < 0) != (m < 0)) m += b;
    } else {
        m = copysign(0.0, b);
    }
    return m;
}

static int64_t imod4(int64_t a) { return ((a % 4) + 4) % 4; }

static double wrap(double a) { return pymod(a + PI, 2 * PI) - PI; }

static double heading_of(int64_t o) { return PI / 2 - (double)imod4(o) * (PI / 2); }

static int64_t orientation(double th) { return imod4((int64_t)nearbyint((PI / 2 - th) / (PI / 2))); }

static const double STEP[4][2] = {{0.0, 1.0}, {1.0, 0.0}, {0.0, -1.0}, {-1.0, 0.0}};

gw_ctx *gw_new(int64_t n) {
    gw_ctx *c = calloc(1, sizeof(gw_ctx));
    if (!c) return NULL;
    c->n = n;
    c->plans = calloc((size_t)(n > 0 ? n : 1), sizeof(gw_plan));
    c->flag = calloc((size_t)(n > 0 ? n : 1), 1);
    c->mark = calloc((size_t)(n > 0 ? n : 1), 1);
    c->rev = calloc((size_t)(n > 0 ? n : 1), sizeof(int64_t));
    if (!c->plans || !c->flag || !c->mark || !c->rev) {
        free(c->plans);
        free(c->flag);
        free(c->mark);
        free(c->rev);
        free(c);
        return NULL;
    }
    return c;
}

static void grid_free(gw_grid *g) {
    free(g->start);
    free(g->items);
    free(g->cell);
    free(g->saved);
}

void gw_free(gw_ctx *c) {
    if (!c) return;
    for (int64_t i = 0; i < c->n; i++) free(c->plans[i].dist);
    free(c->plans);
    grid_free(&c->old);
    grid_free(&c->moved);
    grid_free(&c->radio);
    free(c->buf);
    free(c->flag);
    free(c->mark);
    free(c->rev);
    free(c);
}

void gw_drop_plan(gw_ctx *c, int64_t i) {
    free(c->plans[i].dist);
    c->plans[i].dist = NULL;
}

static int64_t gcell(const gw_grid *g, double x) {
    /* x / h truncated (floor for the non-negative: the others are in the first cell), without
       a call to floor: the cells only sort candidates, which every caller tests exactly */
    double f = x * g->inv;
    if (!(f >= 0.0)) return 0;
    if (f >= (double)(g->g - 1)) return g->g - 1;
    return (int64_t)f;
}

/* Bin the n points (all of them) by cell; ascending module order within a cell. */
static int grid_build(gw_grid *g, double h, double side, const double *pos, int64_t n) {
    g->h = h;
    g->inv = 1.0 / h;
    int64_t gg = (int64_t)floor(side / h) + 1;
    if (gg < 1) gg = 1;
    g->g = gg;
    int64_t cells = gg * gg;
    if (cells + 1 > g->cells_cap) {
        free(g->start);
        g->start = malloc((size_t)(cells + 1) * sizeof(int64_t));
        if (!g->start) return -1;
        g->cells_cap = cells + 1;
    }
    if (n > g->cap) {
        free(g->items);
        free(g->cell);
        g->items = malloc((size_t)n * sizeof(int64_t));
        g->cell = malloc((size_t)n * sizeof(int64_t));
        if (!g->items || !g->cell) return -1;
        g->cap = n;
    }
    memset(g->start, 0, (size_t)(cells + 1) * sizeof(int64_t));
    for (int64_t i = 0; i < n; i++) {
        int64_t k = gcell(g, pos[2 * i]) * gg + gcell(g, pos[2 * i + 1]);
        g->cell[i] = k;
        g->start[k + 1]++;
    }
    for (int64_t k = 0; k < cells; k++) g->start[k + 1] += g->start[k];
    /* fill with a running cursor per cell (start[k] moves on; restored below) */
    for (int64_t i = 0; i < n; i++) g->items[g->start[g->cell[i]]++] = i;
    for (int64_t k = cells; k > 0; k--) g->start[k] = g->start[k - 1];
    g->start[0] = 0;
    return 0;
}

/* The grid g of cell side h of the n positions pos, built again only when they are not the
 * ones it was built from (compared byte for byte: the world's step asks for the grid of the
 * same positions several times, and a caller may have moved a module in place meanwhile). */
static int grid_of(gw_grid *g, double h, double side, const double *pos, int64_t n) {
    size_t bytes = (size_t)(2 * n) * sizeof(double);
    if (g->saved && g->saved_n == n && g->h == h && g->side == side && memcmp(g->saved, pos, bytes) == 0)
        return 0;
    g->saved_n = -1;
    if (grid_build(g, h, side, pos, n) != 0) return -1;
    double *copy = realloc(g->saved, bytes ? bytes : 1);
    if (!copy) return -1;
    memcpy(copy, pos, bytes);
    g->saved = copy, g->saved_n = n, g->side = side;
    return 0;
}

static int ensure_buf(gw_ctx *c, int64_t need) {
    if (need <= c->buf_cap) return 0;
    int64_t cap = need > 2 * c->buf_cap ? need : 2 * c->buf_cap;
    int64_t *b = realloc(c->buf, (size_t)cap * sizeof(int64_t));
    if (!b) return -1;
    c->buf = b;
    c->buf_cap = cap;
    return 0;
}

static int cmp_i64(const void *a, const void *b) {
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* The modules of the cells meeting [x0, x1] x [y0, y1] into c->buf (unsorted); how many. */
static int64_t grid_box(gw_ctx *c, const gw_grid *g, double x0, double y0, double x1, double y1) {
    int64_t cx0 = gcell(g, x0), cx1 = gcell(g, x1), cy0 = gcell(g, y0), cy1 = gcell(g, y1);
    int64_t m = 0;
    for (int64_t x = cx0; x <= cx1; x++) {
        int64_t a = g->start[x * g->g + cy0], b = g->start[x * g->g + cy1 + 1];
        if (ensure_buf(c, m + (b - a)) != 0) return -1;
        for (int64_t k = a; k < b; k++) c->buf[m++] = g->items[k];
    }
    return m;
}

/* -- footprints (collision.py) ------------------------------------------------------------ */
static int overlap(const gw_params *p, double ax, double ay, int ba, double bx, double by, int bb) {
    double d0 = fabs(ax - bx), d1 = fabs(ay - by);
    if (ba && bb) return d0 < p->box_box && d1 < p->box_box;
    if (!ba && !bb) return d0 * d0 + d1 * d1 < p->disc_disc;
    double gx = fmax(d0 - 0.5, 0.0), gy = fmax(d1 - 0.5, 0.0);
    return gx * gx + gy * gy < p->disc_box;
}

/* footprint_clear(pos, box, side, k, at, as_box) over every module, dead ones too. */
static int footprint_clear(gw_ctx *c, const gw_params *p, const gw_arrays *a, int64_t k, double x,
                           double y, int as_box) {
    double half = as_box ? 0.5 : p->r_disc;
    if (!(half - p->eps <= x && x <= p->side - half + p->eps && half - p->eps <= y
          && y <= p->side - half + p->eps))
        return 0;
    int64_t m = grid_box(c, &c->old, x - p->near, y - p->near, x + p->near, y + p->near);
    for (int64_t t = 0; t < m; t++) {
        int64_t j = c->buf[t];
        if (j == k) continue;
        double d0 = fabs(a->pos[2 * j] - x), d1 = fabs(a->pos[2 * j + 1] - y);
        if (!(d0 < p->near && d1 < p->near)) continue;
        if (overlap(p, x, y, as_box, a->pos[2 * j], a->pos[2 * j + 1], a->box[j])) return 0;
    }
    return 1;
}

/* -- path plans (planning.py) ------------------------------------------------------------- */
/* plan_path(ap, window, obstacles, side) of SwarmWorld._plan: the window round the module, ap
 * and the obstacles within plan_around of ap, widened by extra on every side; win: that window
 * before widening (min x, min y, max x, max y). */
static int plan_path(gw_ctx *c, const gw_params *p, const gw_arrays *a, const uint8_t *still,
                     int64_t i, const double ap[2], double extra, gw_plan *out, double win[4]) {
    const double *here = a->pos + 2 * i;
    double mn[2] = {fmin(here[0], ap[0]), fmin(here[1], ap[1])};
    double mx[2] = {fmax(here[0], ap[0]), fmax(here[1], ap[1])};
    int64_t m = grid_box(c, &c->old, ap[0] - p->plan_around, ap[1] - p->plan_around,
                         ap[0] + p->plan_around, ap[1] + p->plan_around);
    if (m < 0) return -1;
    for (int64_t t = 0; t < m; t++) {
        int64_t j = c->buf[t];
        if (!still[j] || j == i) continue;
        double ox = a->pos[2 * j], oy = a->pos[2 * j + 1];
        if (fmax(fabs(ox - ap[0]), fabs(oy - ap[1])) <= p->plan_around) {
            mn[0] = fmin(mn[0], ox), mn[1] = fmin(mn[1], oy);
            mx[0] = fmax(mx[0], ox), mx[1] = fmax(mx[1], oy);
        }
    }
    win[0] = mn[0], win[1] = mn[1], win[2] = mx[0], win[3] = mx[1];
    for (int d = 0; d < 2; d++) mn[d] = mn[d] - extra, mx[d] = mx[d] + extra;
    double lo[2], hi[2], base[2];
    int64_t klo[2], nxy[2];
    for (int d = 0; d < 2; d++) {
        lo[d] = fmax(mn[d] - p->plan_margin, p->r_disc);
        hi[d] = fmin(mx[d] + p->plan_margin, p->side - p->r_disc);
        klo[d] = (int64_t)ceil((lo[d] - ap[d]) / p->plan_h - 1e-9);
        int64_t khi = (int64_t)floor((hi[d] - ap[d]) / p->plan_h + 1e-9);
        base[d] = ap[d] + (double)klo[d] * p->plan_h;
        nxy[d] = khi - klo[d] + 1;
        if (nxy[d] < 1) nxy[d] = 1;
    }
    int64_t nx = nxy[0], ny = nxy[1];
    double *dist = malloc((size_t)(nx * ny) * sizeof(double));
    uint8_t *free_ = malloc((size_t)(nx * ny));
    int64_t *queue = malloc((size_t)(nx * ny) * sizeof(int64_t));
    if (!dist || !free_ || !queue) {
        free(dist), free(free_), free(queue);
        return -1;
    }
    memset(free_, 1, (size_t)(nx * ny));
    double r = p->plan_reach;
    m = grid_box(c, &c->old, lo[0] - r, lo[1] - r, hi[0] + r, hi[1] + r);
    if (m < 0) {
        free(dist), free(free_), free(queue);
        return -1;
    }
    for (int64_t t = 0; t < m; t++) {
        int64_t j = c->buf[t];
        if (!still[j] || j == i) continue;
        double ox = a->pos[2 * j], oy = a->pos[2 * j + 1];
        if (!(ox >= lo[0] - r && oy >= lo[1] - r && ox <= hi[0] + r && oy <= hi[1] + r)) continue;
        int64_t ci = (int64_t)nearbyint((ox - base[0]) / p->plan_h);
        int64_t cj = (int64_t)nearbyint((oy - base[1]) / p->plan_h);
        for (int64_t u = ci - p->patch; u <= ci + p->patch; u++) {
            if (u < 0 || u >= nx) continue;
            double dx = fmax(fabs((base[0] + p->plan_h * (double)u) - ox) - 0.5, 0.0);
            for (int64_t v = cj - p->patch; v <= cj + p->patch; v++) {
                if (v < 0 || v >= ny) continue;
                double dy = fmax(fabs((base[1] + p->plan_h * (double)v) - oy) - 0.5, 0.0);
                if (dx * dx + dy * dy < p->plan_clear2) free_[u * ny + v] = 0;
            }
        }
    }
    int64_t gi = -klo[0], gj = -klo[1];
    for (int64_t k = 0; k < nx * ny; k++) dist[k] = INFINITY;
    int64_t qh = 0, qt = 0;
    if (gi >= 0 && gi < nx && gj >= 0 && gj < ny) {
        free_[gi * ny + gj] = 1;
        dist[gi * ny + gj] = 0.0;
        queue[qt++] = gi * ny + gj;
    }
    static const int DX[8] = {1, -1, 0, 0, 1, 1, -1, -1}, DY[8] = {0, 0, 1, -1, 1, -1, 1, -1};
    while (qh < qt) {
        int64_t k = queue[qh++];
        int64_t u = k / ny, v = k % ny;
        double next = dist[k] + 1.0;
        for (int e = 0; e < 8; e++) {
            int64_t uu = u + DX[e], vv = v + DY[e];
            if (uu < 0 || uu >= nx || vv < 0 || vv >= ny) continue;
            int64_t kk = uu * ny + vv;
            if (!free_[kk] || dist[kk] != INFINITY) continue;
            /* a diagonal step only where it cuts no blocked corner */
            if (e >= 4 && !(free_[uu * ny + v] && free_[u * ny + vv])) continue;
            dist[kk] = next;
            queue[qt++] = kk;
        }
    }
    free(free_);
    free(queue);
    free(out->dist);
    out->dist = dist;
    out->nx = nx, out->ny = ny;
    out->base[0] = base[0], out->base[1] = base[1];
    out->goal[0] = ap[0], out->goal[1] = ap[1];
    return 0;
}

/* PathField.waypoint: 1 and the point in wp, or 0 (nothing of the plan within reach). */
static int waypoint(const gw_params *p, const gw_plan *pl, const double at[2], double wp[2]) {
    if (hypot(at[0] - pl->goal[0], at[1] - pl->goal[1]) <= p->lookahead) {
        wp[0] = pl->goal[0], wp[1] = pl->goal[1];
        return 1;
    }
    double rel[2] = {(at[0] - pl->base[0]) / p->plan_h, (at[1] - pl->base[1]) / p->plan_h};
    double r = p->lookahead / p->plan_h;
    int64_t lo[2], hi[2], lim[2] = {pl->nx, pl->ny};
    for (int d = 0; d < 2; d++) {
        lo[d] = (int64_t)floor(rel[d] - r);
        if (lo[d] < 0) lo[d] = 0;
        hi[d] = (int64_t)ceil(rel[d] + r) + 1;
        if (hi[d] > lim[d]) hi[d] = lim[d];
        if (lo[d] >= hi[d]) return 0;
    }
    double best = INFINITY;
    int64_t bu = -1, bv = -1;
    for (int64_t u = lo[0]; u < hi[0]; u++) {
        double ii = (double)u - rel[0];
        for (int64_t v = lo[1]; v < hi[1]; v++) {
            double jj = (double)v - rel[1];
            double d2 = ii * ii + jj * jj;
            double s = d2 <= r * r ? pl->dist[u * pl->ny + v] : INFINITY;
            if (s == INFINITY) continue;
            s = s + 1e-3 * d2;
            if (s < best) best = s, bu = u, bv = v;
        }
    }
    if (bu < 0) return 0;
    wp[0] = pl->base[0] + p->plan_h * (double)bu;
    wp[1] = pl->base[1] + p->plan_h * (double)bv;
    return 1;
}

/* SwarmWorld._plan: the plan to ap, its window grown until it holds a way to module i or
 * covers the arena (or reaches plan_widest). */
static int plan_grown(gw_ctx *c, const gw_params *p, const gw_arrays *a, const uint8_t *still, int64_t i,
                      const double ap[2], gw_plan *out) {
    double win[4], extra = 0.0, wp[2];
    const double here[2] = {a->pos[2 * i], a->pos[2 * i + 1]};
    if (plan_path(c, p, a, still, i, ap, 0.0, out, win) != 0) return -1;
    while (!waypoint(p, out, here, wp) && extra < p->plan_widest) {
        double lim = p->side - p->r_disc;
        if (win[0] - extra - p->plan_margin <= p->r_disc && win[1] - extra - p->plan_margin <= p->r_disc
            && win[2] + extra + p->plan_margin >= lim && win[3] + extra + p->plan_margin >= lim)
            break;
        extra = extra == 0.0 ? p->plan_margin : 2.0 * extra;
        if (plan_path(c, p, a, still, i, ap, extra, out, win) != 0) return -1;
    }
    return 0;
}

/* -- drive commands ----------------------------------------------------------------------- */
static int inside(const gw_params *p, double x, double y, double half) {
    return x >= half && y >= half && x <= p->side - half && y <= p->side - half;
}

/* SwarmWorld._line_up: 1 with the direction and the reach, or 0. */
static int line_up(gw_ctx *c, const gw_params *p, const gw_arrays *a, int64_t i, int64_t *dir,
                   double *reach_out) {
    int64_t axis = imod4(a->d_port[i] + a->d_o[i]);
    const double *goal = a->d_goal + 2 * i;
    int64_t side[2] = {(axis + 1) % 4, (axis + 3) % 4};
    double rx = a->pos[2 * i] - goal[0], ry = a->pos[2 * i + 1] - goal[1];
    double k0 = -(STEP[side[0]][0] * rx + STEP[side[0]][1] * ry);
    double k1 = -(STEP[side[1]][0] * rx + STEP[side[1]][1] * ry);
    if (k1 < k0) {
        int64_t t = side[0];
        side[0] = side[1], side[1] = t;
    }
    int64_t dirs[3] = {(axis + 2) % 4, side[0], side[1]};
    /* the squares the tests below can meet: within far + 1 of the goal on both axes */
    double w = p->approach_far_tol + 1.0 + p->line_half + 1.0;
    int64_t m = grid_box(c, &c->old, goal[0] - w, goal[1] - w, goal[0] + w, goal[1] + w);
    if (m < 0) return -1;
    int64_t k = 0;
    for (int64_t t = 0; t < m; t++) {
        int64_t j = c->buf[t];
        if (a->box[j] && a->alive[j] && j != i) c->buf[k++] = j;
    }
    m = k;
    for (int e = 0; e < 3; e++) {
        int64_t d = dirs[e];
        double ox = STEP[d][0], oy = STEP[d][1];
        double reach = p->approach_offset;
        while (reach <= p->approach_far_tol) {
            int blocked = 0;
            for (int64_t t = 0; t < m && !blocked; t++) {
                int64_t j = c->buf[t];
                double qx = a->pos[2 * j] - goal[0], qy = a->pos[2 * j + 1] - goal[1];
                double along = qx * ox + qy * oy;
                double across = fabs(qx * oy + qy * -ox);
                blocked = across < p->line_beside && along > -1.0 + p->touch_tol
                          && along < reach + 1.0 - p->touch_tol;
            }
            if (blocked) break;
            double px = goal[0] + reach * ox, py = goal[1] + reach * oy;
            if (inside(p, px, py, p->line_half)) {
                int hit = 0;
                for (int64_t t = 0; t < m && !hit; t++) {
                    int64_t j = c->buf[t];
                    double gx = fmax(fabs(a->pos[2 * j] - px) - 0.5, 0.0);
                    double gy = fmax(fabs(a->pos[2 * j + 1] - py) - 0.5, 0.0);
                    hit = gx * gx + gy * gy < p->plan_clear2;
                }
                if (!hit) {
                    *dir = d;
                    *reach_out = reach;
                    return 1;
                }
            }
            reach += p->approach_step;
        }
    }
    return 0;
}

/* SwarmWorld._corner: corner k of module i's slide into xy. */
static void corner(const gw_params *p, const gw_arrays *a, int64_t i, int64_t k, double xy[2]) {
    xy[0] = a->d_goal[2 * i], xy[1] = a->d_goal[2 * i + 1];
    if (k == 0) return;
    int64_t f = a->d_from[i], b = p->line_legs - 1;
    xy[0] = a->d_goal[2 * i] + a->d_reach[i] * STEP[f][0];
    xy[1] = a->d_goal[2 * i + 1] + a->d_reach[i] * STEP[f][1];
    for (int64_t j = 0; j < k - 1; j++) {
        int64_t d = a->d_bend_dir[i * b + j];
        double len = a->d_bend_len[i * b + j];
        xy[0] = xy[0] + len * STEP[d][0];
        xy[1] = xy[1] + len * STEP[d][1];
    }
}

static int64_t leg_dir(const gw_params *p, const gw_arrays *a, int64_t i, int64_t k) {
    return k == 0 ? a->d_from[i] : a->d_bend_dir[i * (p->line_legs - 1) + k - 1];
}

/* The slide lattice round (cx, cy) (SwarmWorld._lattice): size x size points of spacing
 * approach_step, x major; sqf[e]: a square (module i) may stand there, disc[e]: a disc fits. */
typedef struct {
    int64_t k, size, cells;
    uint8_t *sqf, *disc, *reach;
    int64_t *level, *steps, *par, *queue, *front, *next;
    int64_t nfound, *found; /* candidate cells, in order */
} gw_lattice;

static void lattice_free(gw_lattice *L) {
    free(L->sqf), free(L->disc), free(L->reach), free(L->level), free(L->steps), free(L->par);
    free(L->queue), free(L->front), free(L->next), free(L->found);
}

static int lattice(gw_ctx *c, const gw_params *p, const gw_arrays *a, int64_t i, double cx, double cy,
                   gw_lattice *L) {
    double h = p->approach_step;
    int64_t k = p->line_k, size = 2 * k + 1, cells = size * size;
    memset(L, 0, sizeof(*L));
    L->k = k, L->size = size, L->cells = cells;
    L->sqf = malloc((size_t)cells), L->disc = malloc((size_t)cells), L->reach = calloc((size_t)cells, 1);
    L->level = malloc((size_t)cells * sizeof(int64_t)), L->steps = malloc((size_t)cells * sizeof(int64_t));
    L->par = malloc((size_t)cells * 3 * sizeof(int64_t)), L->queue = malloc((size_t)cells * sizeof(int64_t));
    L->front = malloc((size_t)cells * sizeof(int64_t)), L->next = malloc((size_t)cells * sizeof(int64_t));
    L->found = malloc((size_t)cells * 3 * sizeof(int64_t));
    if (!L->sqf || !L->disc || !L->reach || !L->level || !L->steps || !L->par || !L->queue || !L->front || !L->next
        || !L->found)
        return -1;
    double w = p->line_far + 1.5;
    int64_t m = grid_box(c, &c->old, cx - w, cy - w, cx + w, cy + w);
    if (m < 0) return -1;
    int64_t q = 0;
    for (int64_t t = 0; t < m; t++) {
        int64_t j = c->buf[t];
        if (a->box[j] && a->alive[j] && j != i && fmax(fabs(a->pos[2 * j] - cx), fabs(a->pos[2 * j + 1] - cy)) <= w)
            c->buf[q++] = j;
    }
    for (int64_t u = 0; u < size; u++) {
        double px = cx + h * (double)(u - k);
        for (int64_t v = 0; v < size; v++) {
            double py = cy + h * (double)(v - k);
            int sfree = inside(p, px, py, 0.5), dfree = inside(p, px, py, p->line_half);
            for (int64_t t = 0; t < q && (sfree || dfree); t++) {
                double dx = fabs(a->pos[2 * c->buf[t]] - px), dy = fabs(a->pos[2 * c->buf[t] + 1] - py);
                if (dx < p->line_beside && dy < p->line_beside) sfree = 0;
                double ex = fmax(dx - 0.5, 0.0), ey = fmax(dy - 0.5, 0.0);
                if (ex * ex + ey * ey < p->plan_clear2) dfree = 0;
            }
            L->sqf[u * size + v] = (uint8_t)sfree;
            L->disc[u * size + v] = (uint8_t)dfree;
        }
    }
    return 0;
}

/* SwarmWorld._reached: reach[e] for the disc points connected to the ones already in reach
 * (the seeds, which the caller set in reach and queue[0 .. qt)). */
static void reached(gw_lattice *L, int64_t qt) {
    static const int64_t DU[4] = {1, -1, 0, 0}, DV[4] = {0, 0, 1, -1};
    int64_t size = L->size, qh = 0;
    while (qh < qt) {
        int64_t e = L->queue[qh++], u = e / size, v = e % size;
        for (int s = 0; s < 4; s++) {
            int64_t uu = u + DU[s], vv = v + DV[s];
            if (uu < 0 || uu >= size || vv < 0 || vv >= size) continue;
            int64_t ee = uu * size + vv;
            if (L->disc[ee] && !L->reach[ee]) L->reach[ee] = 1, L->queue[qt++] = ee;
        }
    }
}

/* Seed the flood with the disc points of the lattice's border; how many. */
static int64_t border_seeds(gw_lattice *L) {
    int64_t qt = 0, size = L->size;
    for (int64_t u = 0; u < size; u++)
        for (int64_t v = 0; v < size; v++) {
            int64_t e = u * size + v;
            if ((u == 0 || v == 0 || u == size - 1 || v == size - 1) && L->disc[e] && !L->reach[e])
                L->reach[e] = 1, L->queue[qt++] = e;
        }
    return qt;
}

static int cmp_found(const void *x, const void *y) {
    const int64_t *a = x, *b = y;
    for (int t = 0; t < 3; t++)
        if (a[t] != b[t]) return a[t] < b[t] ? -1 : 1;
    return 0;
}

/* SwarmWorld._slides: the slides from the centre to the points in reach, found[3 t + 2] their
 * end cells in order (fewest legs, fewest steps, order found); par[3 e ..] the parent cell,
 * direction and steps of each cell reached. */
static void slides(const gw_params *p, gw_lattice *L, const int64_t dirs[4]) {
    int64_t size = L->size, k = L->k, centre = k * size + k, nf = 1, order = 0;
    for (int64_t e = 0; e < L->cells; e++) L->level[e] = -1;
    L->level[centre] = 0, L->steps[centre] = 0;
    L->front[0] = centre;
    L->nfound = 0;
    for (int64_t legs = 1; legs <= p->line_legs; legs++) {
        int64_t nn = 0;
        for (int64_t f = 0; f < nf; f++) {
            int64_t from = L->front[f], fa = from / size, fb = from % size;
            for (int e = 0; e < 4; e++) {
                int64_t d = dirs[e], sa = (int64_t)STEP[d][0], sb = (int64_t)STEP[d][1];
                for (int64_t t = 1;; t++) {
                    int64_t u = fa + t * sa, v = fb + t * sb;
                    if (!(u >= 0 && u < size && v >= 0 && v < size && L->sqf[u * size + v])) break;
                    int64_t cell = u * size + v;
                    if (L->level[cell] >= 0 && L->level[cell] < legs) break;
                    if (L->level[cell] < 0) {
                        L->level[cell] = legs;
                        L->steps[cell] = L->steps[from] + t;
                        L->par[3 * cell] = from, L->par[3 * cell + 1] = d, L->par[3 * cell + 2] = t;
                        L->next[nn++] = cell;
                        if (L->reach[cell]) {
                            int64_t *r = L->found + 3 * L->nfound++;
                            r[0] = legs * (L->cells + 1) + L->steps[cell], r[1] = order++, r[2] = cell;
                        }
                    }
                }
            }
        }
        memcpy(L->front, L->next, (size_t)nn * sizeof(int64_t));
        nf = nn;
    }
    qsort(L->found, (size_t)L->nfound, 3 * sizeof(int64_t), cmp_found);
}

/* SwarmWorld._corridor: 1 with module i's line-up set (and, when out is not NULL, its plan in
 * *out), 0 when there is none (the line-up as it was), -1 when memory runs out. still: the
 * plans' obstacles; NULL: worked out here from the drive arrays as they are now. */
static int corridor(gw_ctx *c, const gw_params *p, gw_arrays *a, const uint8_t *still, int64_t i, gw_plan *out) {
    double h = p->approach_step;
    int64_t nb = p->line_legs - 1;
    const double gx0 = a->d_goal[2 * i], gy0 = a->d_goal[2 * i + 1];
    int64_t axis = imod4(a->d_port[i] + a->d_o[i]);
    int64_t side[2] = {(axis + 1) % 4, (axis + 3) % 4};
    double rx = a->pos[2 * i] - gx0, ry = a->pos[2 * i + 1] - gy0;
    double k0 = -(STEP[side[0]][0] * rx + STEP[side[0]][1] * ry);
    double k1 = -(STEP[side[1]][0] * rx + STEP[side[1]][1] * ry);
    if (k1 < k0) {
        int64_t t = side[0];
        side[0] = side[1], side[1] = t;
    }
    const int64_t dirs[4] = {(axis + 2) % 4, side[0], side[1], axis};
    gw_lattice L;
    uint8_t *own = NULL;
    int64_t *saved_dir = malloc((size_t)(nb > 0 ? nb : 1) * sizeof(int64_t));
    double *saved_len = malloc((size_t)(nb > 0 ? nb : 1) * sizeof(double));
    int rc = -1;
    if (lattice(c, p, a, i, gx0, gy0, &L) != 0 || !saved_dir || !saved_len) goto done;
    rc = 0;
    int64_t size = L.size, k = L.k;
    if (!L.sqf[k * size + k]) goto done;
    /* the points a disc reaches from the module: from those within lookahead of it on both
       axes, or where there are none, from the lattice's border */
    int64_t qt = 0;
    for (int64_t u = 0; u < size; u++)
        for (int64_t v = 0; v < size; v++) {
            int64_t e = u * size + v;
            int near = fabs((gx0 + h * (double)(u - k)) - a->pos[2 * i]) <= p->lookahead
                       && fabs((gy0 + h * (double)(v - k)) - a->pos[2 * i + 1]) <= p->lookahead;
            if (near && L.disc[e]) L.reach[e] = 1, L.queue[qt++] = e;
        }
    if (qt == 0) qt = border_seeds(&L);
    reached(&L, qt);
    slides(p, &L, dirs);
    if (!still) {
        rc = -1;
        own = malloc((size_t)(a->n > 0 ? a->n : 1));
        if (!own) goto done;
        rc = 0;
        for (int64_t j = 0; j < a->n; j++)
            own[j] = (uint8_t)(a->alive[j] && (a->box[j] || a->d_mode[j] == p->stop || a->d_status[j] != p->busy));
        still = own;
    }
    int64_t saved_from = a->d_from[i], saved_bends = a->d_bends[i], saved_leg = a->d_leg[i];
    double saved_reach = a->d_reach[i];
    for (int64_t j = 0; j < nb; j++) saved_dir[j] = a->d_bend_dir[i * nb + j], saved_len[j] = a->d_bend_len[i * nb + j];
    const double here[2] = {a->pos[2 * i], a->pos[2 * i + 1]};
    for (int64_t s = 0; s < L.nfound && s < p->line_tries; s++) {
        /* the legs from the docking cell out, into queue (direction, steps pairs) */
        int64_t np_ = 0, centre = k * size + k;
        for (int64_t e = L.found[3 * s + 2]; e != centre; e = L.par[3 * e]) np_++;
        int64_t at = np_;
        for (int64_t e = L.found[3 * s + 2]; e != centre; e = L.par[3 * e]) {
            at--;
            L.queue[2 * at] = L.par[3 * e + 1], L.queue[2 * at + 1] = L.par[3 * e + 2];
        }
        a->d_from[i] = L.queue[0];
        a->d_reach[i] = h * (double)L.queue[1];
        a->d_bends[i] = a->d_leg[i] = np_ - 1;
        for (int64_t j = 1; j < np_; j++) {
            a->d_bend_dir[i * nb + j - 1] = L.queue[2 * j];
            a->d_bend_len[i * nb + j - 1] = h * (double)L.queue[2 * j + 1];
        }
        double ap[2], wp[2];
        corner(p, a, i, a->d_bends[i] + 1, ap);
        gw_plan tmp = {0};
        if (plan_grown(c, p, a, still, i, ap, &tmp) != 0) {
            free(tmp.dist);
            rc = -1;
            goto done;
        }
        if (waypoint(p, &tmp, here, wp)) {
            if (out) {
                free(out->dist);
                *out = tmp;
            } else {
                free(tmp.dist);
            }
            rc = 1;
            goto done;
        }
        free(tmp.dist);
    }
    a->d_from[i] = saved_from, a->d_reach[i] = saved_reach, a->d_bends[i] = saved_bends, a->d_leg[i] = saved_leg;
    for (int64_t j = 0; j < nb; j++) a->d_bend_dir[i * nb + j] = saved_dir[j], a->d_bend_len[i * nb + j] = saved_len[j];
done:
    lattice_free(&L);
    free(own), free(saved_dir), free(saved_len);
    return rc;
}

/* SwarmWorld._escape: the direction in which square i leaves a pocket, -1 when none, -2 when
 * memory runs out. */
static int64_t escape(gw_ctx *c, const gw_params *p, const gw_arrays *a, int64_t i) {
    gw_lattice L;
    int64_t d = -2;
    if (lattice(c, p, a, i, a->pos[2 * i], a->pos[2 * i + 1], &L) == 0) {
        d = -1;
        if (L.sqf[L.k * L.size + L.k]) {
            static const int64_t dirs[4] = {0, 1, 2, 3};
            reached(&L, border_seeds(&L));
            slides(p, &L, dirs);
            if (L.nfound > 0) {
                int64_t e = L.found[2], centre = L.k * L.size + L.k;
                while (L.par[3 * e] != centre) e = L.par[3 * e];
                d = L.par[3 * e + 1];
            }
        }
    }
    lattice_free(&L);
    return d;
}

/* SwarmWorld._drive_commands for the modules new[0..k): their HAL outputs in the arrays. */
int gw_drive(gw_ctx *c, const gw_params *p, gw_arrays *a, int64_t k, const int64_t *idx,
             const int64_t *drive, const int64_t *goal_o, const int64_t *port, const int64_t *gx,
             const int64_t *gy) {
    for (int64_t t = 0; t < k; t++) {
        int64_t i = idx[t], mode = drive[t];
        a->d_mode[i] = mode;
        a->d_status[i] = p->busy;
        a->d_phase[i] = 0;
        a->d_blocked[i] = 0;
        a->d_stuck[i] = 0.0;
        a->d_slid[i] = 0.0;
        a->d_bends[i] = 0;
        a->d_leg[i] = 0;
        gw_drop_plan(c, i);
        if (mode == p->hold || mode == p->go) a->d_o[i] = imod4(goal_o[t]);
        a->d_port[i] = imod4(port[t]);
        if (mode == p->go) {
            double x = (double)gx[t] / 1000.0, y = (double)gy[t] / 1000.0;
            a->d_goal[2 * i] = x, a->d_goal[2 * i + 1] = y;
            int64_t dir = 0;
            double reach = 0.0;
            int in = inside(p, x, y, 0.5);
            int got = in ? line_up(c, p, a, i, &dir, &reach) : 0;
            if (got < 0) return -1;
            if (got) {
                a->d_from[i] = dir;
                a->d_reach[i] = reach;
            } else {
                got = in ? corridor(c, p, a, NULL, i, NULL) : 0;
                if (got < 0) return -1;
                if (!got) a->d_status[i] = p->failed;
            }
        } else if (mode == p->leave) {
            a->d_dir[i] = (imod4(a->d_port[i] + orientation(a->th[i])) + 2) % 4;
        }
    }
    return 0;
}

/* -- motion ------------------------------------------------------------------------------- */
/* Wandering squares that cannot turn into a disc where they are (SwarmWorld._slide_clear):
 * dir[t] for wand[t] = -2 (its disc fits: no slide), -1 (a random axis: the caller draws it)
 * or the axis away from the squares round it. */
int gw_slide_dirs(gw_ctx *c, const gw_params *p, const gw_arrays *a, int64_t k, const int64_t *wand,
                  int64_t *dir) {
    for (int64_t t = 0; t < k; t++) {
        int64_t i = wand[t];
        dir[t] = -2;
        if (!a->box[i]) continue;
        double x = a->pos[2 * i], y = a->pos[2 * i + 1];
        if (footprint_clear(c, p, a, i, x, y, 0)) continue;
        int64_t m = grid_box(c, &c->old, x - 1.5, y - 1.5, x + 1.5, y + 1.5);
        if (m < 0) return -1;
        int64_t q = 0;
        for (int64_t s = 0; s < m; s++) {
            int64_t j = c->buf[s];
            if (j != i && a->box[j] && a->alive[j]
                && fmax(fabs(a->pos[2 * j] - x), fabs(a->pos[2 * j + 1] - y)) < 1.5)
                c->buf[q++] = j;
        }
        if (a->bounced[i] || q == 0) {
            dir[t] = -1;
            continue;
        }
        int64_t out = escape(c, p, a, i);
        if (out == -2) return -1;
        if (out >= 0) {
            dir[t] = out;
            continue;
        }
        /* escape used c->buf: the squares round it again */
        m = grid_box(c, &c->old, x - 1.5, y - 1.5, x + 1.5, y + 1.5);
        if (m < 0) return -1;
        q = 0;
        for (int64_t s = 0; s < m; s++) {
            int64_t j = c->buf[s];
            if (j != i && a->box[j] && a->alive[j]
                && fmax(fabs(a->pos[2 * j] - x), fabs(a->pos[2 * j + 1] - y)) < 1.5)
                c->buf[q++] = j;
        }
        qsort(c->buf, (size_t)q, sizeof(int64_t), cmp_i64);
        double sx = 0.0, sy = 0.0;
        for (int64_t s = 0; s < q; s++) sx += a->pos[2 * c->buf[s]], sy += a->pos[2 * c->buf[s] + 1];
        double vx = x - sx / (double)q, vy = y - sy / (double)q;
        int64_t best = 0;
        double bv = STEP[0][0] * vx + STEP[0][1] * vy;
        for (int64_t d = 1; d < 4; d++) {
            double s = STEP[d][0] * vx + STEP[d][1] * vy;
            if (s > bv) bv = s, best = d;
        }
        dir[t] = best;
    }
    return 0;
}

/* SwarmWorld._align. */
static void align(gw_ctx *c, const gw_params *p, gw_arrays *a, int64_t i) {
    int64_t axis = imod4(a->d_port[i] + a->d_o[i]);
    double cx = a->d_goal[2 * i] + STEP[axis][0], cy = a->d_goal[2 * i + 1] + STEP[axis][1];
    double t = p->align_tol;
    int64_t m = grid_box(c, &c->old, cx - t, cy - t, cx + t, cy + t);
    int64_t best = -1;
    for (int64_t s = 0; s < m; s++) {
        int64_t j = c->buf[s];
        if (j == i || !a->box[j] || !a->alive[j]) continue;
        if (!(fmax(fabs(a->pos[2 * j] - cx), fabs(a->pos[2 * j + 1] - cy)) < t)) continue;
        if (best < 0 || j < best) best = j;
    }
    if (best >= 0) {
        a->d_goal[2 * i] = a->pos[2 * best] - STEP[axis][0];
        a->d_goal[2 * i + 1] = a->pos[2 * best + 1] - STEP[axis][1];
    }
}

/* SwarmWorld._goto for module i; -1 when memory runs out. */
static int go_to(gw_ctx *c, const gw_params *p, gw_arrays *a, const uint8_t *still, int64_t i) {
    double dt = p->dt;
    double hx = a->pos[2 * i], hy = a->pos[2 * i + 1];
    double target_th = heading_of(a->d_o[i]);
    if (a->d_phase[i] == 0) {
        double ap[2];
        corner(p, a, i, a->d_bends[i] + 1, ap);
        if (hypot(hx - ap[0], hy - ap[1]) <= p->approach_tol) {
            a->d_phase[i] = 1;
            gw_drop_plan(c, i);
            return 0;
        }
        gw_plan *pl = &c->plans[i];
        double here[2] = {hx, hy}, wp[2];
        if (pl->dist == NULL || a->d_blocked[i] >= p->replan_blocked) {
            int first = pl->dist == NULL;
            if (plan_grown(c, p, a, still, i, ap, pl) != 0) return -1;
            if (first && !waypoint(p, pl, here, wp)) {
                /* the approach point is out of reach (SwarmWorld._goto): another line-up */
                int got = corridor(c, p, a, still, i, pl);
                if (got < 0) return -1;
                if (got) corner(p, a, i, a->d_bends[i] + 1, ap);
            }
            a->d_blocked[i] = 0;
        }
        if (!waypoint(p, pl, here, wp)) wp[0] = ap[0], wp[1] = ap[1];
        double vx = wp[0] - hx, vy = wp[1] - hy;
        if (a->box[i] && !footprint_clear(c, p, a, i, hx, hy, 0)) {
            double len = hypot(vx, vy);
            /* Python's min(a, b): a unless b < a */
            double step = len < p->speed * dt ? len : p->speed * dt;
            double m = len > 1e-12 ? len : 1e-12;
            a->npos[2 * i] = hx + step * vx / m;
            a->npos[2 * i + 1] = hy + step * vy / m;
            return 0;
        }
        double want = atan2(vy, vx);
        double err = wrap(want - a->th[i]);
        double rate = p->turn_rate * dt;
        double turn = err < rate ? err : rate;
        turn = -p->turn_rate * dt > turn ? -p->turn_rate * dt : turn;
        a->nth[i] = a->th[i] + turn;
        a->nbox[i] = 0;
        if (fabs(err) < PI / 4) {
            double len = hypot(vx, vy);
            double step = len < p->speed * dt ? len : p->speed * dt;
            a->npos[2 * i] = hx + step * cos(a->nth[i]);
            a->npos[2 * i + 1] = hy + step * sin(a->nth[i]);
        }
    } else if (a->d_phase[i] == 1) {
        align(c, p, a, i);
        double err = wrap(target_th - a->th[i]);
        if (fabs(err) <= p->turn_rate * dt) {
            a->nth[i] = target_th;
            a->nbox[i] = 1;
            a->d_phase[i] = 2;
        } else {
            a->nth[i] = a->th[i] + copysign(p->turn_rate * dt, err);
        }
    } else {
        align(c, p, a, i);
        a->nth[i] = target_th;
        a->nbox[i] = 1;
        /* leg by leg along a corridor, outermost first (SwarmWorld._goto) */
        int64_t k = a->d_leg[i];
        double to[2];
        for (;;) {
            corner(p, a, i, k, to);
            if (!(k > 0 && hx == to[0] && hy == to[1])) break;
            k--;
        }
        a->d_leg[i] = k;
        double vx = to[0] - hx, vy = to[1] - hy;
        /* Onto the leg's axis first (SwarmWorld._goto): a square sliding in diagonally from
           the approach point hits the modules on either side of a docking cell in a pocket. */
        const double *out = STEP[leg_dir(p, a, i, k)];
        double along = vx * out[0] + vy * out[1];
        double ax = vx - along * out[0], ay = vy - along * out[1];
        double off = hypot(ax, ay);
        if (off > 1e-9) {
            if (off <= p->speed * dt) {
                a->npos[2 * i] = hx + ax;
                a->npos[2 * i + 1] = hy + ay;
            } else {
                a->npos[2 * i] = hx + p->speed * dt * ax / off;
                a->npos[2 * i + 1] = hy + p->speed * dt * ay / off;
            }
            return 0;
        }
        double dist = hypot(vx, vy);
        if (dist <= p->speed * dt) {
            a->npos[2 * i] = to[0];
            a->npos[2 * i + 1] = to[1];
        } else {
            a->npos[2 * i] = hx + p->speed * dt * vx / dist;
            a->npos[2 * i + 1] = hy + p->speed * dt * vy / dist;
        }
    }
    return 0;
}

/* Whether mover i's proposal leaves the arena or overlaps a live module's (on the grid
 * c->moved of the proposals). */
static int conflict(gw_ctx *c, const gw_params *p, const gw_arrays *a, int64_t i) {
    double x = a->npos[2 * i], y = a->npos[2 * i + 1];
    double half = a->nbox[i] ? 0.5 : p->r_disc;
    if (x < half - p->eps || x > p->side - half + p->eps || y < half - p->eps || y > p->side - half + p->eps)
        return 1;
    const gw_grid *g = &c->moved;
    int64_t cx = gcell(g, x), cy = gcell(g, y);
    int64_t v0 = clampi(cy - 1, 0, g->g - 1), v1 = clampi(cy + 1, 0, g->g - 1);
    for (int64_t u = cx - 1; u <= cx + 1; u++) {
        if (u < 0 || u >= g->g) continue;
        for (int64_t k = g->start[u * g->g + v0]; k < g->start[u * g->g + v1 + 1]; k++) {
            int64_t j = g->items[k];
            if (j == i || !a->alive[j]) continue;
            if (overlap(p, x, y, a->nbox[i], a->npos[2 * j], a->npos[2 * j + 1], a->nbox[j])) return 1;
        }
    }
    return 0;
}

/* One round of collision.reject_overlapping_moves: bad[i], mover i's move conflicts with the
 * proposals as they are (*any: some does). The first round (nrev < 0) tests every mover; a
 * later one only the movers round the nrev moves the last round reverted (rev), since no
 * other mover's neighbourhood changed and none of them conflicted then. */
static int conflicts(gw_ctx *c, const gw_params *p, const gw_arrays *a, const uint8_t *movers, uint8_t *bad,
                     const int64_t *rev, int64_t nrev, int64_t *any) {
    int64_t n = a->n;
    if (grid_build(&c->moved, 1.5, p->side, a->npos, n) != 0) return -1;
    *any = 0;
    memset(bad, 0, (size_t)n);
    if (nrev < 0) {
        for (int64_t i = 0; i < n; i++)
            if (movers[i] && conflict(c, p, a, i)) bad[i] = 1, *any = 1;
        return 0;
    }
    const gw_grid *g = &c->moved;
    for (int64_t t = 0; t < nrev; t++) {
        int64_t r = rev[t];
        int64_t cx = gcell(g, a->npos[2 * r]), cy = gcell(g, a->npos[2 * r + 1]);
        int64_t v0 = clampi(cy - 1, 0, g->g - 1), v1 = clampi(cy + 1, 0, g->g - 1);
        for (int64_t u = cx - 1; u <= cx + 1; u++) {
            if (u < 0 || u >= g->g) continue;
            for (int64_t k = g->start[u * g->g + v0]; k < g->start[u * g->g + v1 + 1]; k++) {
                int64_t i = g->items[k];
                if (!movers[i] || c->mark[i]) continue;
                c->mark[i] = 1;
                if (conflict(c, p, a, i)) bad[i] = 1, *any = 1;
            }
        }
    }
    for (int64_t t = 0; t < nrev; t++) {
        int64_t r = rev[t];
        int64_t cx = gcell(g, a->npos[2 * r]), cy = gcell(g, a->npos[2 * r + 1]);
        int64_t v0 = clampi(cy - 1, 0, g->g - 1), v1 = clampi(cy + 1, 0, g->g - 1);
        for (int64_t u = cx - 1; u <= cx + 1; u++) {
            if (u < 0 || u >= g->g) continue;
            for (int64_t k = g->start[u * g->g + v0]; k < g->start[u * g->g + v1 + 1]; k++) c->mark[g->items[k]] = 0;
        }
    }
    return 0;
}

/* SwarmWorld._move's per-module part and the rejection of moves that overlap or leave the arena:
 * npos/nth/nbox hold the proposals of every module (wanderers' already; slide[t] the axis of
 * wanderer wand[t] from gw_slide_dirs, the random ones drawn). bounced: the rejected ones. */
static int moves(gw_ctx *c, const gw_params *p, gw_arrays *a, const uint8_t *busy, int64_t k,
                 const int64_t *wand, const int64_t *slide, uint8_t *still) {
    int64_t n = a->n;
    double dt = p->dt;
    for (int64_t t = 0; t < k; t++) {
        int64_t i = wand[t], d = slide[t];
        if (d < 0) continue;
        a->npos[2 * i] = a->pos[2 * i] + p->speed * p->dt * STEP[d][0];
        a->npos[2 * i + 1] = a->pos[2 * i + 1] + p->speed * p->dt * STEP[d][1];
        a->nth[i] = a->th[i];
        a->nbox[i] = 1;
    }
    for (int64_t j = 0; j < n; j++)
        still[j] = a->alive[j] && (a->box[j] || a->d_mode[j] == p->stop || a->d_status[j] != p->busy);
    for (int64_t i = 0; i < n; i++) {
        if (!busy[i] || a->d_mode[i] != p->hold) continue;
        double target = heading_of(a->d_o[i]);
        double err = wrap(target - a->th[i]);
        if (fabs(err) <= p->turn_rate * dt) {
            a->nth[i] = target;
            a->nbox[i] = 1;
        } else {
            a->nth[i] = a->th[i] + copysign(p->turn_rate * dt, err);
        }
    }
    for (int64_t i = 0; i < n; i++)
        if (busy[i] && a->d_mode[i] == p->go && go_to(c, p, a, still, i) != 0) return -1;
    for (int64_t i = 0; i < n; i++) {
        if (!busy[i] || a->d_mode[i] != p->leave) continue;
        if (a->d_slid[i] >= p->leave_dist) {
            a->nbox[i] = 0;
        } else {
            int64_t d = a->d_dir[i];
            a->npos[2 * i] = a->pos[2 * i] + p->speed * dt * STEP[d][0];
            a->npos[2 * i + 1] = a->pos[2 * i + 1] + p->speed * dt * STEP[d][1];
        }
    }
    /* reject_overlapping_moves over the live modules, round after round */
    uint8_t *movers = c->flag;
    uint8_t *bad = still; /* still is not needed any more */
    for (int64_t i = 0; i < n; i++) {
        movers[i] = a->alive[i] && (a->npos[2 * i] != a->pos[2 * i] || a->npos[2 * i + 1] != a->pos[2 * i + 1]
                                    || a->nbox[i] != a->box[i]);
        a->bounced[i] = 0;
    }
    int64_t nrev = -1;
    for (int round = 0; round < 64; round++) {
        int64_t any = 0;
        if (conflicts(c, p, a, movers, bad, c->rev, nrev, &any) != 0) return -1;
        if (!any) break;
        nrev = 0;
        for (int64_t i = 0; i < n; i++) {
            if (!bad[i]) continue;
            a->npos[2 * i] = a->pos[2 * i];
            a->npos[2 * i + 1] = a->pos[2 * i + 1];
            a->nbox[i] = a->box[i];
            if (a->box[i]) a->nth[i] = a->th[i];
            movers[i] = 0;
            a->bounced[i] = 1;
            c->rev[nrev++] = i;
        }
    }
    return 0;
}

/* SwarmWorld._progress, on the accepted positions (pos, th, box: the new ones). */
void gw_progress(const gw_params *p, gw_arrays *a, const uint8_t *busy, const double *moved) {
    double dt = p->dt;
    for (int64_t i = 0; i < a->n; i++) {
        if (!busy[i]) continue;
        int64_t mode = a->d_mode[i];
        if (mode == p->hold) {
            if (a->box[i] && fabs(wrap(heading_of(a->d_o[i]) - a->th[i])) < 1e-9) a->d_status[i] = p->done;
        } else if (mode == p->go) {
            if (a->bounced[i]) {
                a->d_blocked[i] += 1;
                a->d_stuck[i] += dt;
                if (a->d_stuck[i] >= p->goto_stuck) a->d_status[i] = p->failed;
            }
            if (a->d_phase[i] == 2
                && fmax(fabs(a->pos[2 * i] - a->d_goal[2 * i]), fabs(a->pos[2 * i + 1] - a->d_goal[2 * i + 1])) < 1e-9
                && a->box[i])
                a->d_status[i] = p->done;
        } else if (mode == p->leave) {
            a->d_slid[i] += moved[i];
            if (a->bounced[i]) a->d_stuck[i] += dt;
            if (a->d_slid[i] >= p->leave_dist && !a->box[i])
                a->d_status[i] = p->done;
            else if (a->d_stuck[i] >= p->leave_stuck)
                a->d_status[i] = p->failed;
        }
    }
}

/* SwarmWorld._move's first part, on the grid of this step's positions (built here, for the
 * whole of motion): busy[i], module i is live, unlatched and its drive command runs; the
 * wanderers among them into wand (ascending; counts[0] of them) and for each the axis it
 * slides along to clear its disc's footprint (gw_slide_dirs: dir[t] -2 none, -1 a random one,
 * which the caller draws: counts[1] of them). */
int gw_motion_begin(gw_ctx *c, const gw_params *p, const gw_arrays *a, uint8_t *busy, int64_t *wand,
                    int64_t *dir, int64_t *counts) {
    if (grid_of(&c->old, 1.5, p->side, a->pos, a->n) != 0) return -1;
    int64_t k = 0, r = 0;
    for (int64_t i = 0; i < a->n; i++) {
        int docked = !a->alive[i];
        for (int64_t q = 0; q < 4; q++) docked |= a->link[4 * i + q] >= 0;
        busy[i] = a->d_status[i] == p->busy && !docked;
        if (busy[i] && a->d_mode[i] == p->wander) wand[k++] = i;
    }
    if (k && gw_slide_dirs(c, p, a, k, wand, dir) != 0) return -1;
    for (int64_t t = 0; t < k; t++) r += dir[t] == -1;
    counts[0] = k, counts[1] = r;
    return 0;
}

/* SwarmWorld._move and _progress after gw_motion_begin: npos/nth/nbox hold copies of pos/th/box
 * and get the accepted moves. The wanderers' step (drive.wander: wand[t] turns by turn[t], as a
 * disc, and steps forward; libm's cos and sin, as math's there), their slides (dir, the random
 * axes drawn), every other drive's move, the rejection of moves that overlap or leave the arena
 * (bounced), each module's distance moved (moved, added to distance) and the drives' progress
 * on the new poses. still: scratch of n bytes. */
int gw_motion(gw_ctx *c, const gw_params *p, gw_arrays *a, const uint8_t *busy, int64_t k, const int64_t *wand,
              const double *turn, const int64_t *dir, uint8_t *still, double *moved, double *distance) {
    double step = p->speed * p->dt;
    for (int64_t t = 0; t < k; t++) {
        int64_t i = wand[t];
        a->nth[i] = a->th[i] + turn[t];
        a->nbox[i] = 0;
        a->npos[2 * i] += step * cos(a->nth[i]);
        a->npos[2 * i + 1] += step * sin(a->nth[i]);
    }
    if (moves(c, p, a, busy, k, wand, dir, still) != 0) return -1;
    for (int64_t i = 0; i < a->n; i++) {
        moved[i] = hypot(a->npos[2 * i] - a->pos[2 * i], a->npos[2 * i + 1] - a->pos[2 * i + 1]);
        distance[i] += moved[i];
    }
    gw_arrays now = *a;
    now.pos = a->npos, now.th = a->nth, now.box = a->nbox;
    gw_progress(p, &now, busy, moved);
    return 0;
}

/* -- sensing ------------------------------------------------------------------------------ */
/* Whether live module k (not a nor b) lies on the sight line from (x, y) to module b's centre:
 * the segment passes within 0.5 (a module's inscribed disc) of k's centre. */
static int hides(const gw_arrays *a, int64_t k, double x, double y, int64_t b) {
    double ex = a->pos[2 * b] - x, ey = a->pos[2 * b + 1] - y;
    double kx = a->pos[2 * k] - x, ky = a->pos[2 * k + 1] - y;
    double len2 = ex * ex + ey * ey;
    double t = len2 > 0.0 ? (kx * ex + ky * ey) / len2 : 0.0;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    double dx = kx - t * ex, dy = ky - t * ey;
    return dx * dx + dy * dy < 0.25;
}

typedef struct {
    double d2;
    int64_t j;
} gw_cand;

static int cmp_cand(const void *x, const void *y) {
    const gw_cand *a = x, *b = y;
    if (a->d2 != b->d2) return a->d2 < b->d2 ? -1 : 1;
    return (a->j > b->j) - (a->j < b->j);
}

/* Where the HAL records' fields lie (byte offsets from numpy's dtypes by name; the widths are
 * checked there): hal_in's, one of its seen slots', hal_out's. */
typedef struct {
    int64_t in_size, now, x, y, heading, drive_status, contact, latched, n_seen, n_in, seen, seen_size,
        rgb, id, bearing, range, inbox;
    int64_t out_size, led, latch, arm, unlatch, camera, n_out, outbox, msg_size, msg_dst, msg_port, drive_new,
        drive, goal_o, port, goal_x, goal_y;
} gw_hal;

static void put32(uint8_t *p, uint32_t v) { memcpy(p, &v, 4); }
static void put16(uint8_t *p, uint16_t v) { memcpy(p, &v, 2); }
static uint32_t get32(const uint8_t *p) {
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

/* SwarmWorld._camera on the grid c->old of this step's positions: what each live module whose
 * camera is on (hal_out's camera 1) sees, into hal_in's n_seen and seen slots. Its k nearest
 * live modules (itself among them, as in the KD-tree query of the Python method; k =
 * seen_max + 2, at most the live count) to its camera point half a unit ahead, within
 * sensor_range, in order of distance (ties: ascending module) and, with occlusion, none hidden
 * behind a nearer live module (hides); of those, the others within the field of view, the
 * first seen_max: LED colour, id, bearing (libm's atan2, as math.atan2 in the Python method)
 * and range, both in thousandths. */
static int camera(gw_ctx *c, const gw_params *p, const gw_arrays *a, const gw_hal *H, uint8_t *hin,
                  const uint8_t *hout) {
    int64_t n = a->n, lives = 0;
    for (int64_t i = 0; i < n; i++) {
        hin[i * H->in_size + H->n_seen] = 0;
        lives += a->alive[i] != 0;
    }
    if (lives < 2) return 0;
    int64_t k = p->seen_max + 2 < lives ? p->seen_max + 2 : lives;
    double r = p->sensor_range, r2 = p->sensor_range * p->sensor_range;
    gw_cand *cand = NULL;
    int64_t cap = 0;
    for (int64_t l = 0; l < n; l++) {
        if (hout[l * H->out_size + H->camera] != 1 || !a->alive[l]) continue;
        double lx = a->pos[2 * l], ly = a->pos[2 * l + 1], th = a->th[l];
        double x = lx + 0.5 * cos(th), y = ly + 0.5 * sin(th);
        int64_t m = grid_box(c, &c->old, x - r, y - r, x + r, y + r);
        if (m < 0) {
            free(cand);
            return -1;
        }
        if (m > cap) {
            gw_cand *nc = realloc(cand, (size_t)m * sizeof(gw_cand));
            if (!nc) {
                free(cand);
                return -1;
            }
            cand = nc;
            cap = m;
        }
        int64_t q = 0;
        for (int64_t s = 0; s < m; s++) {
            int64_t j = c->buf[s];
            if (!a->alive[j]) continue;
            double dx = a->pos[2 * j] - x, dy = a->pos[2 * j + 1] - y;
            double d2 = dx * dx + dy * dy;
            if (d2 < r2) cand[q].d2 = d2, cand[q].j = j, q++;
        }
        qsort(cand, (size_t)q, sizeof(gw_cand), cmp_cand);
        uint8_t *row = hin + l * H->in_size;
        int64_t got = 0, seen = 0;
        for (int64_t s = 0; s < q && got < k && seen < p->seen_max; s++) {
            int64_t j = cand[s].j;
            if (p->occlusion && j != l) {
                int hidden = 0;
                /* only nearer candidates can stand in the way */
                for (int64_t u = 0; u < s && !hidden; u++) {
                    int64_t h = cand[u].j;
                    hidden = h != l && hides(a, h, x, y, j);
                }
                if (hidden) continue;
            }
            got++;
            if (j == l) continue;
            double vx = a->pos[2 * j] - lx, vy = a->pos[2 * j + 1] - ly;
            double bearing = wrap(atan2(vy, vx) - th);
            if (!(fabs(bearing) <= p->fov_half)) continue;
            uint8_t *slot = row + H->seen + seen * H->seen_size;
            put32(slot + H->rgb, get32(hout + j * H->out_size + H->led));
            put32(slot + H->id, (uint32_t)j);
            put16(slot + H->bearing, (uint16_t)(int16_t)nearbyint(bearing * 1000.0));
            double range = nearbyint(hypot(vx, vy) * 1000.0);
            put16(slot + H->range, (uint16_t)(range < 65535.0 ? range : 65535.0));
            seen++;
        }
        row[H->n_seen] = (uint8_t)seen;
    }
    free(cand);
    return 0;
}

/* SwarmWorld._camera alone (the grid built here). */
int gw_camera(gw_ctx *c, const gw_params *p, const gw_arrays *a, const gw_hal *H, uint8_t *hin,
              const uint8_t *hout) {
    if (grid_of(&c->old, 1.5, p->side, a->pos, a->n) != 0) return -1;
    return camera(c, p, a, H, hin, hout);
}

/* SwarmWorld._fill_inputs but the messages (_deliver, which empties every inbox first: n_in is
 * set to 0 here): the clock now (ms), each module's pose in thousandths (heading wrapped to
 * [-pi, pi)), its drive status, contacts (_contacts), latched ports (_latched_bits) and what its
 * camera sees (camera). */
int gw_inputs(gw_ctx *c, const gw_params *p, const gw_arrays *a, const gw_hal *H, uint32_t now, uint8_t *hin,
              const uint8_t *hout) {
    int64_t n = a->n;
    if (grid_of(&c->old, 1.5, p->side, a->pos, n) != 0) return -1;
    double tol = p->touch_tol, tol2 = p->touch_tol * p->touch_tol;
    for (int64_t i = 0; i < n; i++) {
        uint8_t *row = hin + i * H->in_size;
        put32(row + H->now, now);
        put32(row + H->x, (uint32_t)(int32_t)nearbyint(a->pos[2 * i] * 1000.0));
        put32(row + H->y, (uint32_t)(int32_t)nearbyint(a->pos[2 * i + 1] * 1000.0));
        put16(row + H->heading, (uint16_t)(int16_t)nearbyint(wrap(a->th[i]) * 1000.0));
        row[H->drive_status] = (uint8_t)a->d_status[i];
        uint8_t latched = 0, contact = 0;
        for (int64_t q = 0; q < 4; q++)
            if (a->link[4 * i + q] >= 0) latched |= (uint8_t)(1u << q);
        row[H->latched] = latched;
        row[H->n_in] = 0;
        if (a->box[i] && a->alive[i]) {
            int64_t o = orientation(a->th[i]);
            for (int64_t q = 0; q < 4; q++) {
                int64_t d = (q + o) % 4;
                double x = a->pos[2 * i] + STEP[d][0], y = a->pos[2 * i + 1] + STEP[d][1];
                int64_t m = grid_box(c, &c->old, x - tol, y - tol, x + tol, y + tol);
                if (m < 0) return -1;
                for (int64_t s = 0; s < m; s++) {
                    int64_t j = c->buf[s];
                    if (!(a->box[j] && a->alive[j])) continue;
                    double dx = a->pos[2 * j] - x, dy = a->pos[2 * j + 1] - y;
                    if (dx * dx + dy * dy < tol2) {
                        contact |= (uint8_t)(1u << q);
                        break;
                    }
                }
            }
        }
        row[H->contact] = contact;
    }
    return camera(c, p, a, H, hin, hout);
}

/* -- connectors and outboxes -------------------------------------------------------------- */
/* SwarmWorld._connectors: first the unlatching (both halves of every latch a live module opens
 * at a port of hal_out's unlatch); then, for each live square asking at a free port (latch), in
 * module order, the square whose centre lies within touch_tol of the cell beyond that port (the
 * nearest, from the squares before this step's latches), which consents at its facing port (arm
 * or latch) and has that port free: the two latch. made: SwarmWorld.made (bytes). */
int gw_connectors(gw_ctx *c, const gw_params *p, gw_arrays *a, const gw_hal *H, const uint8_t *hout,
                  uint8_t *made) {
    int64_t n = a->n, *link = a->link;
    int asking = 0;
    for (int64_t i = 0; i < n; i++) {
        const uint8_t *o = hout + i * H->out_size;
        if (!a->alive[i]) continue;
        asking |= o[H->latch] != 0;
        if (!o[H->unlatch]) continue;
        for (int64_t q = 0; q < 4; q++) {
            int64_t j = link[4 * i + q];
            if (!(o[H->unlatch] & (1u << q)) || j < 0) continue;
            for (int64_t u = 0; u < 4; u++)
                if (link[4 * j + u] == i) made[4 * j + u] = 0, link[4 * j + u] = -1;
            link[4 * i + q] = -1;
            made[4 * i + q] = 0;
        }
    }
    if (!asking) return 0;
    uint8_t *sq = c->flag;
    for (int64_t i = 0; i < n; i++) sq[i] = a->box[i] && a->alive[i];
    if (grid_of(&c->old, 1.5, p->side, a->pos, n) != 0) return -1;
    double tol = p->touch_tol, tol2 = p->touch_tol * p->touch_tol;
    for (int64_t i = 0; i < n; i++) {
        uint8_t want = hout[i * H->out_size + H->latch];
        if (!want || !a->alive[i]) continue;
        for (int64_t q = 0; q < 4; q++) {
            if (!(want & (1u << q)) || link[4 * i + q] >= 0 || !a->box[i]) continue;
            int64_t d = imod4(q + orientation(a->th[i]));
            double x = a->pos[2 * i] + STEP[d][0], y = a->pos[2 * i + 1] + STEP[d][1];
            int64_t m = grid_box(c, &c->old, x - tol, y - tol, x + tol, y + tol);
            if (m < 0) return -1;
            int64_t j = -1;
            double best = INFINITY;
            for (int64_t s = 0; s < m; s++) {
                int64_t u = c->buf[s];
                if (!sq[u]) continue;
                double dx = a->pos[2 * u] - x, dy = a->pos[2 * u + 1] - y;
                double d2 = dx * dx + dy * dy;
                if (d2 < tol2 && (d2 < best || (d2 == best && u < j))) best = d2, j = u;
            }
            if (j < 0) continue;
            int64_t back = imod4((d + 2) % 4 - orientation(a->th[j]));
            const uint8_t *oj = hout + j * H->out_size;
            if (((oj[H->arm] | oj[H->latch]) & (1u << back)) && link[4 * j + back] < 0) {
                link[4 * i + q] = j;
                link[4 * j + back] = i;
            }
        }
    }
    return 0;
}

/* SwarmWorld._post_messages' first part: the messages in the live modules' outboxes (in module
 * and outbox order) split into the wired ones whose port is latched, addressed to the latched
 * partner at its facing port, and the radio ones (port 4 and up), as they are. With wired and
 * radio NULL, only the counts: counts[0] every message, [1] the wired ones kept, [2] the radio
 * ones. -2: a latch with no way back (a one-sided latch, which the checks report). */
int gw_outbox(const gw_hal *H, const gw_arrays *a, const uint8_t *hout, uint8_t *wired, uint8_t *radio,
              int64_t *counts) {
    int64_t sent = 0, nw = 0, nr = 0, sz = H->msg_size;
    for (int64_t i = 0; i < a->n; i++) {
        const uint8_t *o = hout + i * H->out_size;
        int64_t k = o[H->n_out];
        if (!k || !a->alive[i]) continue;
        for (int64_t t = 0; t < k; t++) {
            const uint8_t *rec = o + H->outbox + t * sz;
            int64_t port = rec[H->msg_port];
            sent++;
            if (port >= 4) {
                if (radio) memcpy(radio + nr * sz, rec, (size_t)sz);
                nr++;
                continue;
            }
            int64_t j = a->link[4 * i + port];
            if (j < 0) continue;
            int64_t back = 0;
            while (back < 4 && a->link[4 * j + back] != i) back++;
            if (back == 4) return -2;
            if (wired) {
                uint8_t *w = wired + nw * sz;
                memcpy(w, rec, (size_t)sz);
                put32(w + H->msg_dst, (uint32_t)j);
                w[H->msg_port] = (uint8_t)back;
            }
            nw++;
        }
    }
    counts[0] = sent, counts[1] = nw, counts[2] = nr;
    return 0;
}

/* collision.overlapping_pairs over the live modules: up to cap pairs (i < j, ascending) into
 * pairs[2 * t]; how many there are (more than cap: call again with room for them all). */
int64_t gw_overlaps(gw_ctx *c, const gw_params *p, const gw_arrays *a, int64_t cap, int64_t *pairs) {
    if (grid_of(&c->old, 1.5, p->side, a->pos, a->n) != 0) return -1;
    const gw_grid *g = &c->old;
    int64_t found = 0;
    for (int64_t i = 0; i < a->n; i++) {
        if (!a->alive[i]) continue;
        double x = a->pos[2 * i], y = a->pos[2 * i + 1];
        int64_t m = grid_box(c, g, x - p->near, y - p->near, x + p->near, y + p->near);
        if (m < 0) return -1;
        qsort(c->buf, (size_t)m, sizeof(int64_t), cmp_i64);
        for (int64_t s = 0; s < m; s++) {
            int64_t j = c->buf[s];
            if (j <= i || !a->alive[j]) continue;
            if (overlap(p, x, y, a->box[i], a->pos[2 * j], a->pos[2 * j + 1], a->box[j])) {
                if (found < cap) pairs[2 * found] = i, pairs[2 * found + 1] = j;
                found++;
            }
        }
    }
    return found;
}

/* -- messages ----------------------------------------------------------------------------- */
/* Where a message record's fields lie (byte offsets and widths, from numpy's dtype by name). */
typedef struct {
    int64_t size, src_off, src_w, dst_off, dst_w, port_off;
} gw_msg_layout;

static int64_t rd(const uint8_t *p, int64_t w) {
    if (w == 1) return p[0];
    if (w == 2) {
        uint16_t v;
        memcpy(&v, p, 2);
        return v;
    }
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

static void wr(uint8_t *p, int64_t w, int64_t v) {
    if (w == 2) {
        uint16_t x = (uint16_t)v;
        memcpy(p, &x, 2);
    } else {
        uint32_t x = (uint32_t)v;
        memcpy(p, &x, 4);
    }
}

/* SwarmWorld._deliver for one part of the step's queue (m records, in queue order): a message
 * to a dead module, or a wired one whose latch no longer joins its sender to its receiver, is
 * lost; the others take the next free inbox slot of their receiver in hal_in (whose n_in are 0
 * before the first part: gw_inputs) and are dropped once inbox_max are taken. cnt (per module,
 * kept across the parts of a step) counts the messages that arrived; tally[0] the ones
 * delivered, tally[1] the dropped ones. */
void gw_deliver(const gw_msg_layout *L, const gw_hal *H, int64_t m, const uint8_t *msgs, const uint8_t *alive,
                const int64_t *link, int64_t radio, int64_t inbox_max, uint8_t *hin, int64_t *cnt, int64_t *tally) {
    for (int64_t t = 0; t < m; t++) {
        const uint8_t *rec = msgs + t * L->size;
        int64_t r = rd(rec + L->dst_off, L->dst_w), port = rec[L->port_off];
        if (!alive[r]) continue;
        if (port < radio) {
            int64_t q = port < 3 ? port : 3;
            if (link[4 * r + q] != rd(rec + L->src_off, L->src_w)) continue;
        }
        uint8_t *row = hin + r * H->in_size;
        if (cnt[r] < inbox_max) {
            memcpy(row + H->inbox + cnt[r] * L->size, rec, (size_t)L->size);
            row[H->n_in] = (uint8_t)(cnt[r] + 1);
            tally[0]++;
        } else {
            tally[1]++;
        }
        cnt[r]++;
    }
}

/* SwarmWorld._expand_broadcasts: of the nr radio records, the unicasts (dst not broadcast), in
 * order, then for each broadcast in turn one copy (its dst set) to every live module within
 * range of its sender (range < 0: every live module) but the sender, in module order. With out
 * NULL, only how many; else into out. */
int64_t gw_expand(gw_ctx *c, const gw_params *p, const gw_arrays *a, const gw_msg_layout *L, int64_t nr,
                  const uint8_t *radio, int64_t broadcast, double range, uint8_t *out) {
    int64_t made = 0, nb = 0;
    for (int64_t b = 0; b < nr; b++) {
        const uint8_t *rec = radio + b * L->size;
        if (rd(rec + L->dst_off, L->dst_w) == broadcast) {
            nb++;
            continue;
        }
        if (out) memcpy(out + made * L->size, rec, (size_t)L->size);
        made++;
    }
    if (!nb) return made;
    if (range >= 0 && grid_of(&c->radio, range > 1.5 ? range : 1.5, p->side, a->pos, a->n) != 0) return -1;
    for (int64_t b = 0; b < nr; b++) {
        const uint8_t *rec = radio + b * L->size;
        if (rd(rec + L->dst_off, L->dst_w) != broadcast) continue;
        int64_t s = rd(rec + L->src_off, L->src_w);
        if (range < 0) {
            for (int64_t j = 0; j < a->n; j++) {
                if (!a->alive[j] || j == s) continue;
                if (out) {
                    memcpy(out + made * L->size, rec, (size_t)L->size);
                    wr(out + made * L->size + L->dst_off, L->dst_w, j);
                }
                made++;
            }
            continue;
        }
        double x = a->pos[2 * s], y = a->pos[2 * s + 1];
        int64_t m = grid_box(c, &c->radio, x - range, y - range, x + range, y + range);
        if (m < 0) return -1;
        qsort(c->buf, (size_t)m, sizeof(int64_t), cmp_i64);
        for (int64_t t = 0; t < m; t++) {
            int64_t j = c->buf[t];
            if (!a->alive[j] || j == s) continue;
            if (!(hypot(a->pos[2 * j] - x, a->pos[2 * j + 1] - y) <= range)) continue;
            if (out) {
                memcpy(out + made * L->size, rec, (size_t)L->size);
                wr(out + made * L->size + L->dst_off, L->dst_w, j);
            }
            made++;
        }
    }
    return made;
}

/* -- the invariant checks ----------------------------------------------------------------- */
/* Whether two live modules overlap (collision.overlapping_pairs finds a pair; -1: no memory),
 * on a grid of cell side 1.5 (at least near): each pair of modules in the same cell or in
 * neighbouring cells once (a cell and the four of its neighbours that come after it). */
static int any_overlap(gw_ctx *c, const gw_params *p, const gw_arrays *a) {
    if (grid_of(&c->old, 1.5, p->side, a->pos, a->n) != 0) return -1;
    const gw_grid *g = &c->old;
    int64_t G = g->g;
    for (int64_t cx = 0; cx < G; cx++) {
        for (int64_t cy = 0; cy < G; cy++) {
            int64_t k = cx * G + cy, s0 = g->start[k], s1 = g->start[k + 1];
            if (s0 == s1) continue;
            /* after this cell: the rest of it and the next in its column, then the next column's three */
            int64_t same_end = cy + 1 < G ? g->start[k + 2] : s1;
            int64_t n0 = 0, n1 = 0;
            if (cx + 1 < G) {
                n0 = g->start[(cx + 1) * G + (cy > 0 ? cy - 1 : 0)];
                n1 = g->start[(cx + 1) * G + (cy + 1 < G ? cy + 1 : G - 1) + 1];
            }
            for (int64_t s = s0; s < s1; s++) {
                int64_t i = g->items[s];
                if (!a->alive[i]) continue;
                double x = a->pos[2 * i], y = a->pos[2 * i + 1];
                for (int64_t t = s + 1; t < same_end; t++) {
                    int64_t j = g->items[t];
                    if (a->alive[j] && overlap(p, x, y, a->box[i], a->pos[2 * j], a->pos[2 * j + 1], a->box[j]))
                        return 1;
                }
                for (int64_t t = n0; t < n1; t++) {
                    int64_t j = g->items[t];
                    if (a->alive[j] && overlap(p, x, y, a->box[i], a->pos[2 * j], a->pos[2 * j + 1], a->box[j]))
                        return 1;
                }
            }
        }
    }
    return 0;
}

/* Whether the world breaks an invariant SwarmWorld._check_world checks (the caller then runs
 * that method to name them): two live modules overlapping; a latch not two-sided (exactly one
 * port of the partner back), or not between squares whose faces touch; a latch the modules
 * saw this step (before) that no construction rule made; a live module whose state is not its
 * ledger's. */
int gw_broken(gw_ctx *c, const gw_params *p, const gw_arrays *a, const int64_t *before, const uint8_t *made,
              const int64_t *state, const int64_t *ledger) {
    int64_t n = a->n;
    for (int64_t i = 0; i < n; i++) {
        if (a->alive[i] && state[i] != ledger[i]) return 1;
        for (int64_t q = 0; q < 4; q++) {
            int64_t j = a->link[4 * i + q];
            if (j < 0) continue;
            int back = 0;
            for (int64_t u = 0; u < 4; u++) back += a->link[4 * j + u] == i;
            if (back != 1) return 1;
            if (!(a->box[i] && a->box[j])) return 1;
            int64_t d = (q + orientation(a->th[i])) % 4;
            double ax = fabs(a->pos[2 * i] + STEP[d][0] - a->pos[2 * j]);
            double ay = fabs(a->pos[2 * i + 1] + STEP[d][1] - a->pos[2 * j + 1]);
            if (!((ax > ay ? ax : ay) < p->touch_tol)) return 1;
            if (before[4 * i + q] == j && !made[4 * i + q]) return 1;
        }
    }
    return any_overlap(c, p, a);
}

/* -- drive commands from the HAL ---------------------------------------------------------- */
/* SwarmWorld._drive_commands: the live modules whose hal_out has a new drive command (drive_new
 * 1), in module order, through gw_drive on the grid of this step's positions (built here). */
int gw_commands(gw_ctx *c, const gw_params *p, gw_arrays *a, const gw_hal *H, const uint8_t *hout) {
    int64_t n = a->n, k = 0;
    for (int64_t i = 0; i < n; i++) k += hout[i * H->out_size + H->drive_new] == 1 && a->alive[i];
    if (!k) return 0;
    if (grid_of(&c->old, 1.5, p->side, a->pos, n) != 0) return -1;
    int64_t *col = malloc((size_t)(6 * k) * sizeof(int64_t));
    if (!col) return -1;
    int64_t *idx = col, *drive = col + k, *goal_o = col + 2 * k, *port = col + 3 * k, *gx = col + 4 * k,
            *gy = col + 5 * k;
    int64_t t = 0;
    for (int64_t i = 0; i < n; i++) {
        const uint8_t *o = hout + i * H->out_size;
        if (o[H->drive_new] != 1 || !a->alive[i]) continue;
        idx[t] = i, drive[t] = o[H->drive], goal_o[t] = o[H->goal_o], port[t] = o[H->port];
        gx[t] = (int32_t)get32(o + H->goal_x), gy[t] = (int32_t)get32(o + H->goal_y);
        t++;
    }
    int rc = gw_drive(c, p, a, k, idx, drive, goal_o, port, gx, gy);
    free(col);
    return rc;
}
