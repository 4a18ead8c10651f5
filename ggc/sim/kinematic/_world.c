/* The kinematic world's kernel (docs/kinematic.md): the physics of n unit-square modules in a
 * square arena and the world's side of the hardware-abstraction interface (HAL) — what each
 * module senses (pose, camera, port contacts and latches, messages) and what its commands do
 * (motion primitives, latches, LED, messages) — one call per phase of a step for all modules.
 *
 * Loaded by ggc/sim/kinematic/native.py, whose FIELDS list the World struct field for field.
 * Every array is allocated by Python except the message queue, the inbox and the path plans,
 * which this file manages (ggc_world_free releases them).
 *
 * Cost per step is linear in the number of modules: every neighbourhood query goes through a
 * uniform grid of cell side grid_h (>= the largest interaction distance), rebuilt per step by
 * linked lists; move rejection re-examines only the movers next to a module it reverted.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846
#define EPS 1e-9
/* Two square faces closer than this touch (ports in contact). */
#define TOUCH 1e-6
/* How much an occluder's footprint is shrunk for the line of sight (grazing does not hide). */
#define SIGHT_SHRINK 0.02
#define MAX_ROUNDS 64
#define RADIO 4

/* Motion primitives (the HAL's drive modes; hal.py names them). */
enum { M_STAY = 0, M_STOP = 1, M_HOLD = 2, M_WANDER = 3, M_GOTO = 4, M_STRAIGHT = 5, M_LEAVE = 6 };
/* Per-step flags reported to a module. */
enum { F_ARRIVED = 1, F_BUMPED = 2, F_LATCH_FAILED = 4 };
/* Latch commands. */
enum { L_NONE = 0, L_LATCH = 1, L_UNLATCH = 2 };

static const int SX[4] = {0, 1, 0, -1};  /* N E S W, as ggc.layout.grid.STEP */
static const int SY[4] = {1, 0, -1, 0};

typedef struct {
    int32_t src, dst, port, due;
    uint8_t data[16];
} Msg;

typedef struct {
    double bx, by, gx, gy;
    int32_t nx, ny;
    float d[];  /* nx * ny lattice distances to the goal (row-major in x), INFINITY: unreachable */
} Plan;

typedef struct {
    /* sizes and parameters */
    int64_t n, grid_w, cam_max, occlusion, latency, replan_blocked;
    double side, dt, speed, turn_rate, turn_noise, sensor_range, half_fov, loss, radio_range,
        approach_tol, plan_h, plan_clear, plan_margin, lookahead, leave_min, leave_stuck, grid_h;
    int64_t step, link_version;
    /* physical state */
    double *x, *y, *th, *distance, *moved;
    uint8_t *box, *alive;
    int32_t *link;      /* n x 4: the module latched at each port (world direction), -1 */
    int32_t *ev; int64_t n_ev;  /* the pairs latched by the last act (2 per pair, at most 2n) */
    uint16_t *led;      /* what each module's LED shows (its state) */
    /* motion layer */
    uint8_t *mode, *leave_dir;
    double *gx, *gy, *gth, *slid, *stuck;
    int32_t *blocked;
    Plan **plan;
    /* HAL inputs */
    uint8_t *flags, *ports;         /* ports: bits 0-3 contact, bits 4-7 latched */
    uint8_t *cam_on;
    int32_t *cam_n, *cam_who;        /* cam_who: n x cam_max */
    uint16_t *cam_led;
    double *cam_range, *cam_bearing;
    /* HAL outputs */
    uint8_t *cmd_new, *cmd_mode, *cmd_arg, *cmd_latch;  /* cmd_latch: n x 4 */
    double *cmd_x, *cmd_y, *cmd_th;
    /* messages */
    Msg *outbox; int64_t n_out, out_cap;
    Msg *inbox; int64_t n_in, in_cap;
    int32_t *in_start;               /* n + 1 */
    Msg *queue; int64_t q_head, q_len, q_cap;
    int64_t sent, lost, undeliverable, delivered;
    /* scratch */
    int32_t *head, *next, *prev, *cell;  /* grid: grid_w^2 heads; per module links and cell */
    double *nx, *ny, *nth;
    uint8_t *nbox, *mover, *bad, *nflags;
    int32_t *list_a, *list_b;
    /* generator */
    uint64_t rng[4];
} World;

/* -- random numbers: xoshiro256** (Blackman & Vigna), as ggc/sim/kernel --------------------- */
static inline uint64_t rotl(uint64_t v, int k) { return (v << k) | (v >> (64 - k)); }

static uint64_t next_u64(uint64_t *s) {
    const uint64_t result = rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0]; s[3] ^= s[1]; s[1] ^= s[2]; s[0] ^= s[3];
    s[2] ^= t; s[3] = rotl(s[3], 45);
    return result;
}

static double next_double(uint64_t *s) { return (double)(next_u64(s) >> 11) * 0x1.0p-53; }

static double uniform(uint64_t *s, double a, double b) { return a + (b - a) * next_double(s); }

static double normal(uint64_t *s) {
    /* Box-Muller, one of the pair: log(1 - u) is finite for u in [0, 1). */
    double u1 = next_double(s), u2 = next_double(s);
    return sqrt(-2.0 * log(1.0 - u1)) * cos(2.0 * PI * u2);
}

static double wrap(double a) { return a - 2.0 * PI * floor((a + PI) / (2.0 * PI)); }

static double r_disc(void) { return sqrt(2.0) / 2.0; }

/* -- the grid ---------------------------------------------------------------------------------- */
static int64_t grid_coord(const World *w, double v) {
    int64_t c = (int64_t)floor(v / w->grid_h);
    if (c < 0) c = 0;
    if (c >= w->grid_w) c = w->grid_w - 1;
    return c;
}

static int64_t cell_of(const World *w, double x, double y) {
    return grid_coord(w, y) * w->grid_w + grid_coord(w, x);
}

static void grid_insert(World *w, int32_t i, int64_t c) {
    w->cell[i] = (int32_t)c;
    w->prev[i] = -1;
    w->next[i] = w->head[c];
    if (w->head[c] >= 0) w->prev[w->head[c]] = i;
    w->head[c] = i;
}

static void grid_remove(World *w, int32_t i) {
    int32_t c = w->cell[i];
    if (c < 0) return;
    if (w->prev[i] >= 0) w->next[w->prev[i]] = w->next[i]; else w->head[c] = w->next[i];
    if (w->next[i] >= 0) w->prev[w->next[i]] = w->prev[i];
    w->cell[i] = -1;
}

/* Every live module into the grid at (xs, ys). */
static void grid_build(World *w, const double *xs, const double *ys) {
    int64_t nc = w->grid_w * w->grid_w;
    for (int64_t c = 0; c < nc; c++) w->head[c] = -1;
    for (int64_t i = w->n - 1; i >= 0; i--) {
        if (w->alive[i]) grid_insert(w, (int32_t)i, cell_of(w, xs[i], ys[i]));
        else w->cell[i] = -1;
    }
}

/* The grid cells within r of (x, y), as an inclusive range. */
static void cell_range(const World *w, double x, double y, double r, int64_t *x0, int64_t *x1,
                       int64_t *y0, int64_t *y1) {
    *x0 = grid_coord(w, x - r); *x1 = grid_coord(w, x + r);
    *y0 = grid_coord(w, y - r); *y1 = grid_coord(w, y + r);
}

/* -- footprints -------------------------------------------------------------------------------- */
/* Whether two footprints overlap (discs of radius r_disc, or axis-aligned unit squares);
 * touching is not overlapping. The same expressions as collision.footprints_overlap. */
static int overlap(double ax, double ay, int abox, double bx, double by, int bbox) {
    const double R = r_disc();
    double dx = fabs(ax - bx), dy = fabs(ay - by);
    if (abox && bbox) return dx < 1.0 - EPS && dy < 1.0 - EPS;
    if (!abox && !bbox) return dx * dx + dy * dy < (2 * R) * (2 * R) - EPS;
    double gx = dx - 0.5 > 0.0 ? dx - 0.5 : 0.0, gy = dy - 0.5 > 0.0 ? dy - 0.5 : 0.0;
    return gx * gx + gy * gy < R * R - EPS;
}

static int outside(const World *w, double x, double y, int box) {
    double half = box ? 0.5 : r_disc();
    return x < half - EPS || x > w->side - half + EPS || y < half - EPS || y > w->side - half + EPS;
}

/* Whether module k's footprint at (x, y) (square if as_box) would overlap a live module other
 * than k at the positions in the grid (xs, ys, box). */
static int hits_any(const World *w, const double *xs, const double *ys, const uint8_t *bx,
                    int32_t k, double x, double y, int as_box) {
    int64_t x0, x1, y0, y1;
    cell_range(w, x, y, 2 * r_disc() + 1e-6, &x0, &x1, &y0, &y1);
    for (int64_t cy = y0; cy <= y1; cy++)
        for (int64_t cx = x0; cx <= x1; cx++)
            for (int32_t j = w->head[cy * w->grid_w + cx]; j >= 0; j = w->next[j])
                if (j != k && overlap(x, y, as_box, xs[j], ys[j], bx[j])) return 1;
    return 0;
}

static int latched(const World *w, int64_t i) {
    const int32_t *l = w->link + 4 * i;
    return l[0] >= 0 || l[1] >= 0 || l[2] >= 0 || l[3] >= 0;
}

/* Whether module i's square face d touches module j's opposite face. */
static int touching(const World *w, int64_t i, int d, int64_t j) {
    return w->box[i] && w->box[j] && fabs(w->x[j] - w->x[i] - SX[d]) <= TOUCH
           && fabs(w->y[j] - w->y[i] - SY[d]) <= TOUCH;
}

/* The live module whose face touches module i's face d (-1: none); the grid must hold the
 * current positions. */
static int32_t contact_at(const World *w, int64_t i, int d) {
    if (!w->box[i]) return -1;
    int32_t l = w->link[4 * i + d];
    if (l >= 0) return l;
    double px = w->x[i] + SX[d], py = w->y[i] + SY[d];
    int64_t x0, x1, y0, y1;
    cell_range(w, px, py, 0.01, &x0, &x1, &y0, &y1);
    for (int64_t cy = y0; cy <= y1; cy++)
        for (int64_t cx = x0; cx <= x1; cx++)
            for (int32_t j = w->head[cy * w->grid_w + cx]; j >= 0; j = w->next[j])
                if (j != i && touching(w, i, d, j)) return j;
    return -1;
}

/* Obstacles of a path plan: modules that do not move (latched, or held for a docking). */
static int obstacle(const World *w, int64_t k) {
    return w->alive[k] && w->box[k] && (latched(w, k) || w->mode[k] == M_HOLD);
}

/* -- path plans -------------------------------------------------------------------------------- */
/* Where to steer from (ax, ay) along plan p (planning.PathField.waypoint): of the reachable
 * lattice points within lookahead, the one nearest the goal along the plan (ties: the nearest);
 * the goal itself once it is that close. Returns 0 when nothing of the plan is within reach. */
static int plan_waypoint(const World *w, const Plan *p, double ax, double ay, double *wx, double *wy) {
    const double H = w->plan_h;
    if (hypot(ax - p->gx, ay - p->gy) <= w->lookahead) { *wx = p->gx; *wy = p->gy; return 1; }
    double rx = (ax - p->bx) / H, ry = (ay - p->by) / H, r = w->lookahead / H;
    int64_t lx = (int64_t)floor(rx - r), ly = (int64_t)floor(ry - r);
    int64_t hx = (int64_t)ceil(rx + r) + 1, hy = (int64_t)ceil(ry + r) + 1;
    if (lx < 0) lx = 0;
    if (ly < 0) ly = 0;
    if (hx > p->nx) hx = p->nx;
    if (hy > p->ny) hy = p->ny;
    if (lx >= hx || ly >= hy) return 0;
    double best = INFINITY;
    int64_t bi = -1, bj = -1;
    for (int64_t i = lx; i < hx; i++)
        for (int64_t j = ly; j < hy; j++) {
            double di = (double)i - rx, dj = (double)j - ry, d2 = di * di + dj * dj;
            float dist = p->d[i * p->ny + j];
            if (d2 > r * r || isinf(dist)) continue;
            double s = (double)dist + 1e-3 * d2;
            if (s < best) { best = s; bi = i; bj = j; }
        }
    if (bi < 0) return 0;
    *wx = p->bx + H * (double)bi;
    *wy = p->by + H * (double)bj;
    return 1;
}

/* The breadth-first distance field to the goal (gx, gy) over the lattice window covering the
 * mover (mx, my) and the goal with `margin` to spare, blocked round every obstacle's unit
 * square (planning.plan_path with the window given by its corners). NULL: no memory. */
static Plan *plan_window(const World *w, double gx, double gy, double mx, double my, double margin) {
    const double R = r_disc(), H = w->plan_h;
    double lox = fmax(fmin(mx, gx) - margin, R), loy = fmax(fmin(my, gy) - margin, R);
    double hix = fmin(fmax(mx, gx) + margin, w->side - R), hiy = fmin(fmax(my, gy) + margin, w->side - R);
    int64_t kxl = (int64_t)ceil((lox - gx) / H - 1e-9), kyl = (int64_t)ceil((loy - gy) / H - 1e-9);
    int64_t kxh = (int64_t)floor((hix - gx) / H + 1e-9), kyh = (int64_t)floor((hiy - gy) / H + 1e-9);
    if (kxl > 0) kxl = 0;  /* the goal is always on the lattice */
    if (kyl > 0) kyl = 0;
    if (kxh < 0) kxh = 0;
    if (kyh < 0) kyh = 0;
    int64_t nx = kxh - kxl + 1, ny = kyh - kyl + 1, cells = nx * ny;
    Plan *p = malloc(sizeof(Plan) + (size_t)cells * sizeof(float));
    uint8_t *freec = malloc((size_t)cells);
    int32_t *queue = malloc((size_t)cells * sizeof(int32_t));
    if (!p || !freec || !queue) { free(p); free(freec); free(queue); return NULL; }
    p->bx = gx + (double)kxl * H; p->by = gy + (double)kyl * H;
    p->gx = gx; p->gy = gy; p->nx = (int32_t)nx; p->ny = (int32_t)ny;
    memset(freec, 1, (size_t)cells);
    double reach = 0.5 + R + w->plan_clear, r2 = (R + w->plan_clear) * (R + w->plan_clear);
    double wx0 = p->bx, wy0 = p->by, wx1 = p->bx + H * (double)(nx - 1), wy1 = p->by + H * (double)(ny - 1);
    int64_t x0, x1, y0, y1;
    cell_range(w, 0.5 * (wx0 + wx1), 0.5 * (wy0 + wy1), 0.5 * fmax(wx1 - wx0, wy1 - wy0) + reach,
               &x0, &x1, &y0, &y1);
    for (int64_t cy = y0; cy <= y1; cy++)
        for (int64_t cx = x0; cx <= x1; cx++)
            for (int32_t k = w->head[cy * w->grid_w + cx]; k >= 0; k = w->next[k]) {
                if (!obstacle(w, k)) continue;
                double ox = w->x[k], oy = w->y[k];
                if (ox < wx0 - reach || ox > wx1 + reach || oy < wy0 - reach || oy > wy1 + reach) continue;
                int64_t i0 = (int64_t)floor((ox - reach - p->bx) / H), i1 = (int64_t)ceil((ox + reach - p->bx) / H);
                int64_t j0 = (int64_t)floor((oy - reach - p->by) / H), j1 = (int64_t)ceil((oy + reach - p->by) / H);
                if (i0 < 0) i0 = 0;
                if (j0 < 0) j0 = 0;
                if (i1 > nx - 1) i1 = nx - 1;
                if (j1 > ny - 1) j1 = ny - 1;
                for (int64_t i = i0; i <= i1; i++) {
                    double dx = fabs(p->bx + H * (double)i - ox) - 0.5;
                    if (dx < 0) dx = 0;
                    for (int64_t j = j0; j <= j1; j++) {
                        double dy = fabs(p->by + H * (double)j - oy) - 0.5;
                        if (dy < 0) dy = 0;
                        if (dx * dx + dy * dy < r2) freec[i * ny + j] = 0;
                    }
                }
            }
    int64_t gi = -kxl, gj = -kyl, g = gi * ny + gj;
    freec[g] = 1;
    for (int64_t c = 0; c < cells; c++) p->d[c] = INFINITY;
    p->d[g] = 0.0f;
    int64_t qh = 0, qt = 0;
    queue[qt++] = (int32_t)g;
    while (qh < qt) {
        int64_t c = queue[qh++], ci = c / ny, cj = c % ny;
        float next = p->d[c] + 1.0f;
        for (int di = -1; di <= 1; di++)
            for (int dj = -1; dj <= 1; dj++) {
                if (!di && !dj) continue;
                int64_t ti = ci + di, tj = cj + dj;
                if (ti < 0 || tj < 0 || ti >= nx || tj >= ny) continue;
                int64_t t = ti * ny + tj;
                if (!freec[t] || !isinf(p->d[t])) continue;
                /* a diagonal step only where it cuts no blocked corner */
                if (di && dj && !(freec[ci * ny + tj] && freec[ti * ny + cj])) continue;
                p->d[t] = next;
                queue[qt++] = (int32_t)t;
            }
    }
    free(freec);
    free(queue);
    return p;
}

/* Plan module i's path to its goal: the window grows (margin x2, three tries) until the plan
 * reaches the module. */
static void replan(World *w, int64_t i) {
    free(w->plan[i]);
    w->plan[i] = NULL;
    double margin = w->plan_margin, wx, wy;
    for (int attempt = 0; attempt < 3; attempt++, margin *= 2.0) {
        Plan *p = plan_window(w, w->gx[i], w->gy[i], w->x[i], w->y[i], margin);
        if (!p) return;
        free(w->plan[i]);
        w->plan[i] = p;
        if (plan_waypoint(w, p, w->x[i], w->y[i], &wx, &wy)) return;
    }
}

/* The plan module i follows now (tests compare it with planning.py): its shape into out. */
int64_t ggc_world_plan_shape(World *w, int64_t i, double *out) {
    const Plan *p = w->plan[i];
    if (!p) return 0;
    out[0] = p->bx; out[1] = p->by; out[2] = p->gx; out[3] = p->gy;
    out[4] = p->nx; out[5] = p->ny;
    return 1;
}

void ggc_world_plan_copy(World *w, int64_t i, float *out) {
    const Plan *p = w->plan[i];
    if (p) memcpy(out, p->d, (size_t)p->nx * (size_t)p->ny * sizeof(float));
}

/* -- messages ---------------------------------------------------------------------------------- */
static int push(World *w, const Msg *m) {
    if (w->q_head + w->q_len == w->q_cap) {
        if (w->q_head > 0) {
            memmove(w->queue, w->queue + w->q_head, (size_t)w->q_len * sizeof(Msg));
            w->q_head = 0;
        }
        if (w->q_len == w->q_cap) {
            int64_t cap = w->q_cap ? 2 * w->q_cap : 1024;
            Msg *q = realloc(w->queue, (size_t)cap * sizeof(Msg));
            if (!q) return -1;
            w->queue = q;
            w->q_cap = cap;
        }
    }
    w->queue[w->q_head + w->q_len++] = *m;
    return 0;
}

/* One delivery of m to dst (lost with probability `loss`). */
static int enqueue(World *w, const Msg *m, int32_t dst, int32_t due) {
    if (w->loss >= 1.0 || (w->loss > 0.0 && next_double(w->rng) < w->loss)) { w->lost++; return 0; }
    Msg q = *m;
    q.dst = dst;
    q.due = due;
    return push(w, &q);
}

static int in_radio_range(const World *w, int64_t a, int64_t b) {
    if (w->radio_range < 0) return 1;
    return hypot(w->x[a] - w->x[b], w->y[a] - w->y[b]) <= w->radio_range;
}

/* The outbox into the queue: a port message goes to the module in contact at that port, a
 * radio message to its addressee (dst >= 0) or to every live module in range (dst -1). */
static int send_all(World *w, int32_t due) {
    for (int64_t k = 0; k < w->n_out; k++) {
        const Msg *m = &w->outbox[k];
        int64_t s = m->src;
        if (s < 0 || s >= w->n || !w->alive[s]) continue;
        w->sent++;
        if (m->port >= 0 && m->port < 4) {
            int32_t to = contact_at(w, s, m->port);
            if (to < 0) { w->undeliverable++; continue; }
            if (enqueue(w, m, to, due)) return -1;
        } else if (m->port == RADIO && m->dst >= 0) {
            if (m->dst >= w->n || !w->alive[m->dst] || !in_radio_range(w, s, m->dst)) {
                w->undeliverable++;
                continue;
            }
            if (enqueue(w, m, m->dst, due)) return -1;
        } else if (m->port == RADIO) {
            if (w->radio_range < 0) {
                for (int64_t j = 0; j < w->n; j++)
                    if (j != s && w->alive[j] && enqueue(w, m, (int32_t)j, due)) return -1;
            } else {
                int64_t x0, x1, y0, y1;
                cell_range(w, w->x[s], w->y[s], w->radio_range, &x0, &x1, &y0, &y1);
                /* grid order is not module order: collect, then enqueue in module order */
                int64_t cnt = 0;
                for (int64_t cy = y0; cy <= y1; cy++)
                    for (int64_t cx = x0; cx <= x1; cx++)
                        for (int32_t j = w->head[cy * w->grid_w + cx]; j >= 0; j = w->next[j])
                            if (j != s && in_radio_range(w, s, j)) w->list_a[cnt++] = j;
                for (int64_t a = 1; a < cnt; a++) {
                    int32_t v = w->list_a[a];
                    int64_t b = a - 1;
                    while (b >= 0 && w->list_a[b] > v) { w->list_a[b + 1] = w->list_a[b]; b--; }
                    w->list_a[b + 1] = v;
                }
                for (int64_t a = 0; a < cnt; a++)
                    if (enqueue(w, m, w->list_a[a], due)) return -1;
            }
        } else {
            w->undeliverable++;
        }
    }
    w->n_out = 0;
    return 0;
}

/* Messages due by step `now` into the inbox, grouped by addressee (arrival order within). A
 * port message arrives only if its two modules are still in contact; its port becomes the
 * receiver's. */
static int deliver(World *w, int32_t now) {
    int64_t cnt = 0;
    while (cnt < w->q_len && w->queue[w->q_head + cnt].due <= now) cnt++;
    if (cnt > w->in_cap) {
        Msg *b = realloc(w->inbox, (size_t)cnt * sizeof(Msg));
        if (!b) return -1;
        w->inbox = b;
        w->in_cap = cnt;
    }
    for (int64_t i = 0; i <= w->n; i++) w->in_start[i] = 0;
    int64_t kept = 0;
    Msg *src = w->queue + w->q_head;
    for (int64_t k = 0; k < cnt; k++) {
        Msg *m = &src[k];
        if (!w->alive[m->dst]) { m->dst = -1; continue; }
        if (m->port < 4) {
            if (!w->alive[m->src] || (w->link[4 * m->src + m->port] != m->dst
                                      && !touching(w, m->src, m->port, m->dst))) {
                m->dst = -1;
                continue;
            }
        }
        w->in_start[m->dst + 1]++;
        kept++;
    }
    for (int64_t i = 0; i < w->n; i++) w->in_start[i + 1] += w->in_start[i];
    for (int64_t i = 0; i < w->n; i++) w->list_b[i] = w->in_start[i];
    for (int64_t k = 0; k < cnt; k++) {
        Msg m = src[k];
        if (m.dst < 0) { w->undeliverable++; continue; }
        if (m.port < 4) m.port = (m.port + 2) % 4;
        w->inbox[w->list_b[m.dst]++] = m;
    }
    w->n_in = kept;
    w->delivered += kept;
    w->q_head += cnt;
    w->q_len -= cnt;
    if (w->q_len == 0) w->q_head = 0;
    return 0;
}

/* -- sensing ----------------------------------------------------------------------------------- */
/* Whether the segment a->b passes through the footprint centred at (cx, cy), shrunk by
 * SIGHT_SHRINK. */
static int blocks_sight(double ax, double ay, double bx, double by, double cx, double cy, int box) {
    double vx = bx - ax, vy = by - ay;
    if (!box) {
        double L2 = vx * vx + vy * vy, t = L2 > 0 ? ((cx - ax) * vx + (cy - ay) * vy) / L2 : 0.0;
        if (t < 0) t = 0;
        if (t > 1) t = 1;
        double px = ax + t * vx - cx, py = ay + t * vy - cy, r = r_disc() - SIGHT_SHRINK;
        return px * px + py * py < r * r;
    }
    double h = 0.5 - SIGHT_SHRINK, t0 = 0.0, t1 = 1.0;
    double a[2] = {ax, ay}, v[2] = {vx, vy}, c[2] = {cx, cy};
    for (int k = 0; k < 2; k++) {
        if (fabs(v[k]) < 1e-12) {
            if (a[k] < c[k] - h || a[k] > c[k] + h) return 0;
            continue;
        }
        double ta = (c[k] - h - a[k]) / v[k], tb = (c[k] + h - a[k]) / v[k];
        if (ta > tb) { double s = ta; ta = tb; tb = s; }
        if (ta > t0) t0 = ta;
        if (tb < t1) t1 = tb;
        if (t0 >= t1) return 0;
    }
    return 1;
}

/* Module i's camera: the live modules whose centres lie within sensor_range of its front face's
 * centre and within the field of view, nearest first (ties: lower index), without those hidden
 * behind another module's footprint (occlusion on), at most cam_max. */
static void camera(World *w, int64_t i) {
    const double R = r_disc();
    int64_t K = w->cam_max;
    double cx = w->x[i] + 0.5 * cos(w->th[i]), cy = w->y[i] + 0.5 * sin(w->th[i]);
    int64_t x0, x1, y0, y1, nc = 0, no = 0;
    int32_t *cand = w->list_a, *occ = w->list_b;
    double dist[64];
    const double reach2 = (w->sensor_range + R) * (w->sensor_range + R);
    const double range2 = w->sensor_range * w->sensor_range;
    cell_range(w, cx, cy, w->sensor_range + R, &x0, &x1, &y0, &y1);
    for (int64_t gy = y0; gy <= y1; gy++)
        for (int64_t gx = x0; gx <= x1; gx++)
            for (int32_t j = w->head[gy * w->grid_w + gx]; j >= 0; j = w->next[j]) {
                if (j == i) continue;
                double vx = w->x[j] - cx, vy = w->y[j] - cy, d2 = vx * vx + vy * vy;
                if (d2 > reach2) continue;
                if (no < w->n) occ[no++] = j;
                if (d2 > range2 || nc >= 64) continue;
                double d = sqrt(d2);
                if (d > 1e-9 && fabs(wrap(atan2(vy, vx) - w->th[i])) > w->half_fov) continue;
                /* insertion by (distance, index) */
                int64_t b = nc - 1;
                while (b >= 0 && (dist[b] > d || (dist[b] == d && cand[b] > j))) {
                    dist[b + 1] = dist[b];
                    cand[b + 1] = cand[b];
                    b--;
                }
                dist[b + 1] = d;
                cand[b + 1] = j;
                nc++;
            }
    int32_t seen = 0;
    for (int64_t a = 0; a < nc && seen < K; a++) {
        int32_t j = cand[a];
        int hidden = 0;
        if (w->occlusion)
            for (int64_t b = 0; b < no && !hidden; b++) {
                int32_t k = occ[b];
                if (k != j && blocks_sight(cx, cy, w->x[j], w->y[j], w->x[k], w->y[k], w->box[k])) hidden = 1;
            }
        if (hidden) continue;
        int64_t o = i * K + seen;
        w->cam_who[o] = j;
        w->cam_led[o] = w->led[j];
        w->cam_range[o] = dist[a];
        w->cam_bearing[o] = wrap(atan2(w->y[j] - cy, w->x[j] - cx) - w->th[i]);
        seen++;
    }
    w->cam_n[i] = seen;
}

/* Fill every module's HAL inputs for the step about to run: port contacts and latches,
 * messages due, and camera sightings for the modules whose camera is on. */
int ggc_world_sense(World *w) {
    int64_t n = w->n;
    int32_t now = (int32_t)(w->step + 1);
    grid_build(w, w->x, w->y);
    for (int64_t i = 0; i < n; i++) {
        uint8_t bits = 0;
        if (w->alive[i])
            for (int d = 0; d < 4; d++) {
                if (w->link[4 * i + d] >= 0) bits |= (uint8_t)(0x11 << d);
                else if (contact_at(w, i, d) >= 0) bits |= (uint8_t)(1 << d);
            }
        w->ports[i] = bits;
        w->cam_n[i] = 0;
    }
    if (deliver(w, now)) return -1;
    for (int64_t i = 0; i < n; i++)
        if (w->alive[i] && w->cam_on[i]) camera(w, i);
    return 0;
}

/* -- acting ------------------------------------------------------------------------------------ */
static void latches(World *w) {
    for (int64_t i = 0; i < w->n; i++)
        for (int d = 0; d < 4; d++) {
            uint8_t c = w->cmd_latch[4 * i + d];
            if (c == L_NONE) continue;
            w->cmd_latch[4 * i + d] = L_NONE;
            if (!w->alive[i]) continue;
            int o = (d + 2) % 4;
            if (c == L_UNLATCH) {
                int32_t k = w->link[4 * i + d];
                if (k >= 0) { w->link[4 * k + o] = -1; w->link[4 * i + d] = -1; w->link_version++; }
            } else if (w->link[4 * i + d] < 0) {
                int32_t k = contact_at(w, i, d);
                if (k < 0 || w->link[4 * k + o] >= 0) { w->nflags[i] |= F_LATCH_FAILED; continue; }
                w->link[4 * i + d] = k;
                w->link[4 * k + o] = (int32_t)i;
                w->link_version++;
                if (w->n_ev + 2 <= 4 * w->n) { w->ev[w->n_ev++] = (int32_t)i; w->ev[w->n_ev++] = k; }
                /* (choice) ports are compass ports: a latched module faces north */
                w->th[i] = PI / 2;
                w->th[k] = PI / 2;
            }
        }
}

static void commands(World *w) {
    for (int64_t i = 0; i < w->n; i++) {
        if (!w->cmd_new[i]) continue;
        w->cmd_new[i] = 0;
        if (!w->alive[i]) continue;
        w->mode[i] = w->cmd_mode[i];
        w->gx[i] = w->cmd_x[i]; w->gy[i] = w->cmd_y[i]; w->gth[i] = w->cmd_th[i];
        w->blocked[i] = 0;
        free(w->plan[i]);
        w->plan[i] = NULL;
        if (latched(w, i)) continue;
        if (w->mode[i] == M_HOLD) {
            /* squares up where it stands: its square lies inside its disc */
            w->box[i] = 1;
            w->th[i] = PI / 2;
        } else if (w->mode[i] == M_LEAVE) {
            int d = w->cmd_arg[i] & 3;
            w->leave_dir[i] = (uint8_t)d;
            w->box[i] = 1;
            w->th[i] = atan2(SY[d], SX[d]);
            w->slid[i] = 0.0;
            w->stuck[i] = 0.0;
        }
    }
    /* Plans after every command: a module squared up for a docking this step is an obstacle. */
    for (int64_t i = 0; i < w->n; i++)
        if (w->alive[i] && w->mode[i] == M_GOTO && !w->plan[i] && !latched(w, i)) replan(w, i);
}

/* The move module i would make over dt, into nx, ny, nth, nbox. */
static void propose(World *w, int64_t i) {
    const double dt = w->dt;
    int bumped = (w->flags[i] & F_BUMPED) != 0;
    double x = w->x[i], y = w->y[i], th = w->th[i];
    switch (w->mode[i]) {
    case M_STOP:
        if (w->box[i]) w->nbox[i] = 0;  /* a disc again once clear */
        break;
    case M_WANDER:
        if (w->box[i]) { w->nbox[i] = 0; break; }
        {
            double turn = bumped ? uniform(w->rng, -PI, PI) : normal(w->rng) * w->turn_noise * sqrt(dt);
            double h = th + turn, step = w->speed * dt;
            w->nth[i] = h;
            w->nx[i] = x + step * cos(h);
            w->ny[i] = y + step * sin(h);
        }
        break;
    case M_GOTO: {
        double gx = w->gx[i], gy = w->gy[i];
        if (hypot(gx - x, gy - y) <= w->approach_tol) {
            double err = wrap(w->gth[i] - th);
            if (fabs(err) <= w->turn_rate * dt) {
                w->nx[i] = gx; w->ny[i] = gy; w->nth[i] = w->gth[i]; w->nbox[i] = 1;
            } else {
                w->nth[i] = th + copysign(w->turn_rate * dt, err);
            }
            break;
        }
        double wx = gx, wy = gy;
        if (w->plan[i]) {
            if (bumped) {
                if (++w->blocked[i] >= w->replan_blocked) { w->blocked[i] = 0; replan(w, i); }
            } else {
                w->blocked[i] = 0;
            }
            if (!w->plan[i] || !plan_waypoint(w, w->plan[i], x, y, &wx, &wy)) { wx = gx; wy = gy; }
        }
        double vx = wx - x, vy = wy - y, gdist = hypot(vx, vy);
        double err = wrap(atan2(vy, vx) - th), lim = w->turn_rate * dt;
        double h = th + (err > lim ? lim : err < -lim ? -lim : err);
        if (bumped) { h = th + uniform(w->rng, -1.5, 1.5); err = 0.0; }
        w->nth[i] = h;
        if (fabs(err) < 0.35) {  /* else it turns on the spot (a differential drive can) */
            double step = fmin(w->speed * dt, gdist);
            w->nx[i] = x + step * cos(h);
            w->ny[i] = y + step * sin(h);
        }
        break;
    }
    case M_STRAIGHT: {
        double vx = w->gx[i] - x, vy = w->gy[i] - y, dist = hypot(vx, vy);
        double step = fmin(w->speed * dt, dist);
        if (dist > 0) { w->nx[i] = x + vx * (step / dist); w->ny[i] = y + vy * (step / dist); }
        if (dist - step < 1e-6) { w->nx[i] = w->gx[i]; w->ny[i] = w->gy[i]; }
        break;
    }
    case M_LEAVE: {
        if (w->slid[i] >= w->leave_min && !outside(w, x, y, 0) && !hits_any(w, w->x, w->y, w->box, (int32_t)i, x, y, 0)) {
            w->nbox[i] = 0;  /* out of the port and clear: a disc again, free to turn */
            break;
        }
        int d = w->leave_dir[i];
        w->nx[i] = x + w->speed * dt * SX[d];
        w->ny[i] = y + w->speed * dt * SY[d];
        break;
    }
    default:  /* M_STAY, M_HOLD */
        break;
    }
}

/* Revert the proposed moves that overlap or leave the arena, round after round, until the
 * configuration is overlap-free (collision.reject_overlapping_moves, the Python reference). */
static void reject(World *w) {
    int64_t n = w->n, na = 0;
    grid_build(w, w->nx, w->ny);
    int32_t *check = w->list_a, *reverted = w->list_b;
    for (int64_t i = 0; i < n; i++)
        if (w->mover[i]) check[na++] = (int32_t)i;
    for (int round = 0; round < MAX_ROUNDS && na > 0; round++) {
        int64_t nb = 0;
        for (int64_t a = 0; a < na; a++) {
            int32_t i = check[a];
            if (!w->mover[i]) continue;
            if (outside(w, w->nx[i], w->ny[i], w->nbox[i])
                || hits_any(w, w->nx, w->ny, w->nbox, i, w->nx[i], w->ny[i], w->nbox[i])) {
                w->bad[i] = 1;
            }
        }
        for (int64_t a = 0; a < na; a++) {
            int32_t i = check[a];
            if (!w->bad[i]) continue;
            w->bad[i] = 0;
            w->mover[i] = 0;
            w->nflags[i] |= F_BUMPED;
            if (w->box[i]) w->nth[i] = w->th[i];  /* a square's heading is its footprint */
            w->nx[i] = w->x[i]; w->ny[i] = w->y[i]; w->nbox[i] = w->box[i];
            grid_remove(w, i);
            grid_insert(w, i, cell_of(w, w->x[i], w->y[i]));
            reverted[nb++] = i;
        }
        /* Only a mover next to a reverted module can have a new overlap. */
        na = 0;
        for (int64_t b = 0; b < nb; b++) {
            int32_t r = reverted[b];
            int64_t x0, x1, y0, y1;
            cell_range(w, w->nx[r], w->ny[r], 2 * r_disc() + 1e-6, &x0, &x1, &y0, &y1);
            for (int64_t cy = y0; cy <= y1; cy++)
                for (int64_t cx = x0; cx <= x1; cx++)
                    for (int32_t j = w->head[cy * w->grid_w + cx]; j >= 0; j = w->next[j])
                        if (w->mover[j] && !w->bad[j]) { w->bad[j] = 2; check[na++] = j; }
        }
        for (int64_t a = 0; a < na; a++) w->bad[check[a]] = 0;
    }
}

static void leave_stuck(World *w, int64_t i) {
    /* blocked: another way out, weighted towards the middle of the arena */
    double cx = w->side / 2 - w->x[i], cy = w->side / 2 - w->y[i], wt[4], sum = 0.0;
    for (int k = 0; k < 4; k++) {
        double v = cx * SX[k] + cy * SY[k] + 1.0;
        wt[k] = v > 0.1 ? v : 0.1;
    }
    wt[w->leave_dir[i]] = 0.0;
    for (int k = 0; k < 4; k++) sum += wt[k];
    double u = next_double(w->rng) * sum, acc = 0.0;
    int pick = 3;
    for (int k = 0; k < 4; k++) {
        acc += wt[k];
        if (acc > u) { pick = k; break; }
    }
    w->leave_dir[i] = (uint8_t)pick;
    w->stuck[i] = 0.0;
}

/* Apply every module's HAL outputs and advance one step: LEDs are the controller's to write;
 * latches, drive commands, messages (sent now, delivered 1 + latency steps later), then the
 * proposed moves, resolved overlap-free, and the flags the next sense reports. */
int ggc_world_act(World *w) {
    int64_t n = w->n;
    int32_t now = (int32_t)(w->step + 1);
    /* flags still holds what the last step reported (a bump steers this step's proposals);
     * this step's go into nflags */
    for (int64_t i = 0; i < n; i++) w->nflags[i] = 0;
    w->n_ev = 0;
    latches(w);
    commands(w);
    if (send_all(w, (int32_t)(now + 1 + w->latency))) return -1;
    for (int64_t i = 0; i < n; i++) {
        w->nx[i] = w->x[i]; w->ny[i] = w->y[i]; w->nth[i] = w->th[i]; w->nbox[i] = w->box[i];
        w->mover[i] = 0;
        w->bad[i] = 0;
        if (!w->alive[i] || latched(w, i)) continue;
        propose(w, i);
        w->mover[i] = (uint8_t)(w->nx[i] != w->x[i] || w->ny[i] != w->y[i] || w->nbox[i] != w->box[i]);
    }
    reject(w);
    for (int64_t i = 0; i < n; i++) {
        if (!w->alive[i]) { w->moved[i] = 0.0; continue; }
        double dx = w->nx[i] - w->x[i], dy = w->ny[i] - w->y[i];
        double m = (dx != 0.0 || dy != 0.0) ? sqrt(dx * dx + dy * dy) : 0.0;
        w->moved[i] = m;
        w->distance[i] += m;
        w->x[i] = w->nx[i]; w->y[i] = w->ny[i]; w->th[i] = w->nth[i]; w->box[i] = w->nbox[i];
        if (latched(w, i)) continue;
        switch (w->mode[i]) {
        case M_GOTO:
            if (w->box[i] && w->x[i] == w->gx[i] && w->y[i] == w->gy[i]) {
                w->nflags[i] |= F_ARRIVED;
                w->mode[i] = M_STAY;
                free(w->plan[i]);
                w->plan[i] = NULL;
            }
            break;
        case M_STRAIGHT:
            if (w->x[i] == w->gx[i] && w->y[i] == w->gy[i]) { w->nflags[i] |= F_ARRIVED; w->mode[i] = M_STAY; }
            break;
        case M_LEAVE:
            if (!w->box[i]) { w->nflags[i] |= F_ARRIVED; w->mode[i] = M_STAY; }
            else if (m > 0) { w->slid[i] += m; w->stuck[i] = 0.0; }
            else {
                w->stuck[i] += w->dt;
                if (w->stuck[i] > w->leave_stuck) leave_stuck(w, i);
            }
            break;
        default:
            break;
        }
    }
    for (int64_t i = 0; i < n; i++) w->flags[i] = w->nflags[i];
    w->step++;
    return 0;
}

/* -- set-up and checks ------------------------------------------------------------------------- */
/* Centres of the n modules placed uniformly at random, one after another, no two discs
 * overlapping, and their headings; -1 when a module finds no room in 10,000 draws. */
int64_t ggc_world_place(World *w) {
    const double R = r_disc(), lo = R + 0.01, hi = w->side - R - 0.01;
    int64_t nc = w->grid_w * w->grid_w;
    for (int64_t c = 0; c < nc; c++) w->head[c] = -1;
    for (int64_t i = 0; i < w->n; i++) {
        int ok = 0;
        double x = 0, y = 0;
        for (int t = 0; t < 10000 && !ok; t++) {
            x = uniform(w->rng, lo, hi);
            y = uniform(w->rng, lo, hi);
            ok = !hits_any(w, w->x, w->y, w->box, (int32_t)i, x, y, 0);
        }
        if (!ok) return -1;
        w->x[i] = x; w->y[i] = y;
        w->th[i] = uniform(w->rng, -PI, PI);
        grid_insert(w, (int32_t)i, cell_of(w, x, y));
    }
    return 0;
}

/* Every violated physical invariant as (code, a, b) triples into out (at most cap): 1 two
 * footprints overlap, 2 a latch is one-sided or holds a dead module, 3 a latched pair is not in
 * adjacent cells at facing square faces, 4 a module is outside the arena. Returns the count. */
int64_t ggc_world_check(World *w, int32_t *out, int64_t cap) {
    int64_t cnt = 0;
#define REPORT(c, a, b) do { if (cnt < cap) { out[3 * cnt] = (c); out[3 * cnt + 1] = (int32_t)(a); \
        out[3 * cnt + 2] = (int32_t)(b); } cnt++; } while (0)
    grid_build(w, w->x, w->y);
    for (int64_t i = 0; i < w->n; i++) {
        if (!w->alive[i]) continue;
        if (outside(w, w->x[i], w->y[i], w->box[i])) REPORT(4, i, -1);
        int64_t x0, x1, y0, y1;
        cell_range(w, w->x[i], w->y[i], 2 * r_disc() + 1e-6, &x0, &x1, &y0, &y1);
        for (int64_t cy = y0; cy <= y1; cy++)
            for (int64_t cx = x0; cx <= x1; cx++)
                for (int32_t j = w->head[cy * w->grid_w + cx]; j >= 0; j = w->next[j])
                    if (j > i && overlap(w->x[i], w->y[i], w->box[i], w->x[j], w->y[j], w->box[j]))
                        REPORT(1, i, j);
        for (int d = 0; d < 4; d++) {
            int32_t k = w->link[4 * i + d];
            if (k < 0) continue;
            if (k >= w->n || !w->alive[k] || w->link[4 * k + (d + 2) % 4] != i) REPORT(2, i, k);
            else if (k > i && !touching(w, i, d, k)) REPORT(3, i, k);
        }
    }
#undef REPORT
    return cnt;
}

/* The live module touching module i's face d, with the grid of the last phase (-1: none). */
int32_t ggc_world_touching(World *w, int64_t i, int64_t d) { return contact_at(w, i, (int)d); }

void ggc_world_drop_plan(World *w, int64_t i) {
    free(w->plan[i]);
    w->plan[i] = NULL;
}

void ggc_world_free(World *w) {
    for (int64_t i = 0; i < w->n; i++) { free(w->plan[i]); w->plan[i] = NULL; }
    free(w->queue); w->queue = NULL; w->q_cap = w->q_len = w->q_head = 0;
    free(w->inbox); w->inbox = NULL; w->in_cap = w->n_in = 0;
}
