"""The module controller's C sources that ``ggc firmware`` writes beside the tables: the HAL
(``ggc_hal.h``), the controller's interface (``ggc_controller.h``) and its state machine
(``ggc_controller.c``). They do not depend on the rule set: the controller reads the tables
through ``ggc_rules.h``. docs/firmware.md specifies the HAL and the protocol."""

from __future__ import annotations

__all__ = ["HAL_H", "CONTROLLER_H", "CONTROLLER_C", "SOURCES"]

HAL_H = r"""#ifndef GGC_HAL_H
#define GGC_HAL_H

/* The hardware-abstraction interface (HAL) of the ggc module controller: what a module's
 * hardware gives the controller at every step (ggc_hal_in_t) and what the controller asks of it
 * (ggc_hal_out_t). A robot fills one ggc_hal_in_t from its sensors, calls ggc_step, and carries
 * out the ggc_hal_out_t; a simulator does the same for all its modules at once (ggc_step_all).
 * Units: lengths in 1/1000 of a module's side, angles in milliradians, time in milliseconds.
 * Only fixed-width integer types: the layout does not depend on the width of int.
 * docs/firmware.md specifies every field and the protocol. */

#include <stdint.h>

/* Ports in the module's own frame, clockwise: N E S W; the radio is port 4. */
#define GGC_RADIO 4u
/* Radio addressee meaning every module in range (never a module's id). */
#define GGC_BROADCAST 0xFFFFFFFFu

#define GGC_MSG_DATA 16u    /* payload bytes of one message */
#define GGC_SEEN_MAX 4u     /* camera sightings per step */
#define GGC_INBOX_MAX 8u    /* messages received per step */
#define GGC_OUTBOX_MAX 8u   /* messages sent per step */

/* Drive commands, carried out by the robot's motion layer until done or replaced. */
#define GGC_DRIVE_STOP 0u    /* stand still */
#define GGC_DRIVE_WANDER 1u  /* drive forward with a heading random walk; turn away after a bump */
#define GGC_DRIVE_HOLD 2u    /* turn in place to orientation goal_o and stand still, squared up */
#define GGC_DRIVE_GOTO 3u    /* go round obstacles to (goal_x, goal_y), arrive squared up facing goal_o,
                              * the last stretch slid straight, along the axis of own port `port`
                              * or, where that is blocked, across it; FAILED when neither is free */
#define GGC_DRIVE_LEAVE 4u   /* back away from own port `port` until clear of the structure */
#define GGC_DRIVE_CARRY 5u   /* a structure's pilot: carry the whole structure rigidly (every latch
                              * kept) until this module stands at (goal_x, goal_y) facing goal_o,
                              * the last stretch slid along the axis of own port `port`; only the
                              * pilot's command moves the structure; FAILED when blocked too long */

/* Progress of the running drive command. */
#define GGC_STATUS_BUSY 0u
#define GGC_STATUS_DONE 1u
#define GGC_STATUS_FAILED 2u

/* One message: on a docked port (a wire through the latched connector) or by radio. */
typedef struct {
    uint32_t src;                 /* the sender's id */
    uint32_t dst;                 /* radio: the addressee's id or GGC_BROADCAST; port: ignored */
    uint8_t port;                 /* sent: own port 0-3 or GGC_RADIO; received: the port it came in by */
    uint8_t type;                 /* GGC_MSG_* (ggc_controller.h) */
    uint8_t data[GGC_MSG_DATA];
    uint16_t reserved;            /* 0: pads the message to 28 bytes */
} ggc_msg_t;

/* What the camera sees of one module: its LED colour, its tag and where it is. */
typedef struct {
    uint32_t rgb;                 /* LED colour 0xRRGGBB */
    uint32_t id;                  /* the module's id, read from its tag */
    int16_t bearing;              /* mrad, relative to the heading, counter-clockwise positive */
    uint16_t range;               /* from this module's centre, 1/1000 side */
} ggc_sighting_t;

/* The HAL's inputs for one step. */
typedef struct {
    uint32_t now;                 /* clock, ms (monotonic) */
    int32_t x, y;                 /* position (GPS), 1/1000 side, y north */
    int16_t heading;              /* compass: direction of the N port, mrad counter-clockwise from east */
    uint8_t drive_status;         /* GGC_STATUS_* of the running drive command */
    uint8_t contact;              /* bit p: own port p touches another module's face */
    uint8_t latched;              /* bit p: the connector at own port p is engaged */
    uint8_t n_seen;               /* sightings in seen[] (nearest first) */
    uint8_t n_in;                 /* messages in in[] */
    uint8_t reserved;
    ggc_sighting_t seen[GGC_SEEN_MAX];
    ggc_msg_t in[GGC_INBOX_MAX];
} ggc_hal_in_t;

/* The HAL's outputs for one step. */
typedef struct {
    int32_t goal_x, goal_y;       /* GGC_DRIVE_GOTO's goal */
    uint32_t led;                 /* LED colour 0xRRGGBB */
    uint16_t state;               /* telemetry: the module's state after the step */
    uint16_t applied_rule;        /* telemetry: the rule (1-based) applied this step, 0: none */
    uint8_t drive_new;            /* 1: start the drive command below (else keep the running one) */
    uint8_t drive;                /* GGC_DRIVE_* */
    uint8_t goal_o;               /* orientation for HOLD and GOTO: world direction 0-3 (N E S W) of the N port */
    uint8_t port;                 /* GOTO, CARRY: the own port that docks (the approach runs along its
                                   * axis); LEAVE: the own port to back away from */
    uint8_t latch;                /* bit p: close the connector at own port p */
    uint8_t arm;                  /* bit p: let a partner close the connector at own port p */
    uint8_t unlatch;              /* bit p: open the connector at own port p */
    uint8_t camera;               /* 1: the camera is wanted next step */
    uint8_t mode;                 /* telemetry: GGC_MODE_* */
    uint8_t applied_role;         /* telemetry: the side (0, 1) of applied_rule this module played */
    uint8_t applied_port;         /* telemetry: the own port it was applied through */
    uint8_t n_out;                /* messages in out[] */
    ggc_msg_t out[GGC_OUTBOX_MAX];
} ggc_hal_out_t;

#endif /* GGC_HAL_H */
"""

CONTROLLER_H = r"""#ifndef GGC_CONTROLLER_H
#define GGC_CONTROLLER_H

/* The ggc module controller: the whole behaviour of one module as an event-driven state
 * machine over the rule tables (ggc_rules.h) behind the HAL (ggc_hal.h). All of a module's
 * state is one ggc_module_t: no globals, no heap, fixed size. docs/firmware.md: the protocol. */

#include <stdint.h>
#include "ggc_hal.h"

/* Modes (docs/kinematic.md's behaviours). */
#define GGC_MODE_WANDER 0u      /* free, driving about, camera on */
#define GGC_MODE_STATIONARY 1u  /* free, standing still (a seed may start here) */
#define GGC_MODE_APPROACH 2u    /* free, driving to a docking pose it was offered */
#define GGC_MODE_DOCKED 3u      /* in a structure */
#define GGC_MODE_DECOMPOSING 4u /* in a structure told to decompose (ASA): reversals only */
#define GGC_MODE_LEAVING 5u     /* just freed: backing away from the structure */

/* Message types (docs/firmware.md, "Messages"). */
#define GGC_MSG_STATE 1u        /* port: my state is ... */
#define GGC_MSG_DOCK_REQ 2u     /* radio, relayed on ports: a free module asks to dock */
#define GGC_MSG_DOCK_OFFER 3u   /* radio: a growth point offers a port and the pose to dock at */
#define GGC_MSG_DOCK_CANCEL 4u  /* radio: the offer is declined or given up */
#define GGC_MSG_PROPOSE 5u      /* port: apply this rule with me */
#define GGC_MSG_ACCEPT 6u       /* port: yes, I am locked for it */
#define GGC_MSG_REFUSE 7u       /* port: no */
#define GGC_MSG_COMMIT 8u       /* port: apply it now (both apply in the step it arrives) */
#define GGC_MSG_SIZE 9u         /* port, towards the seed: the structure grew or shrank */
#define GGC_MSG_ASA 10u         /* radio broadcast: a seed's structure size */
#define GGC_MSG_DECOMPOSE 11u   /* port, flooded: decompose */
#define GGC_MSG_COMPLETE 12u    /* port, flooded: the target is complete */
#define GGC_MSG_CLAIM 13u       /* radio broadcast: a seed's position (its target's room is taken) */
#define GGC_MSG_DOCK_BUSY 14u   /* radio: the growth point holds its port for another requester */
#define GGC_MSG_HOLD 15u        /* port, flooded from a pilot: hold still, the structure is to move */
#define GGC_MSG_HELD 16u        /* port, towards the pilot: all beyond this port hold (or refuse) */
#define GGC_MSG_RELEASE 17u     /* port, flooded from the pilot: the move is over */

#define GGC_CLAIMS 4u           /* claims a free module remembers */

#define GGC_NO_STATE 0xFFFFu

/* Run-time parameters, the same for every module (a robot compiles them in). */
typedef struct {
    uint32_t wander_min, wander_max;          /* ms in WANDER before standing still */
    uint32_t stationary_min, stationary_max;  /* ms in STATIONARY before wandering */
    uint32_t offer_wait;                      /* ms a requester waits for an offer */
    uint32_t request_retry;                   /* ms before asking the same free module again */
    uint32_t linger;                          /* ms a requester stays by a structure, asking again */
    uint32_t reserve_time;                    /* ms a growth point keeps a port for an offer */
    uint32_t approach_time;                   /* ms an approach may take */
    uint32_t lock_time;                       /* ms a port handshake may take */
    uint32_t edge_period;                     /* a rule of weight 1 fires once per edge_period ms per pair */
    uint32_t msi;                             /* ASA message sending interval, ms (0: no ASA) */
    uint32_t claim_period;                    /* ms between a seed's claims (0: no seed room) */
    uint32_t seed_gap;                        /* room kept between two targets, 1/1000 side */
    uint32_t arena_w, arena_h;                /* the arena (0, 0: unbounded), 1/1000 side */
    uint32_t stall_time;                      /* ms a seed's structure may stay below its largest size
                                               * before it decomposes (0: never) */
    uint16_t destroy_odds;                    /* chance (/65536) that a chosen destroy rule is tried */
    uint16_t mpp;                             /* ASA propagation probability (/65535) */
    uint16_t psplit;                          /* ASA split probability at equal size (/65535) */
    uint16_t max_hops;                        /* relay hops a docking request may travel */
} ggc_config_t;

/* One module's whole state. */
typedef struct {
    ggc_config_t cfg;
    uint32_t rng;                 /* xorshift32 state (never 0) */
    uint32_t last_now;
    uint32_t mode_until;          /* WANDER/STATIONARY: when to switch */
    uint32_t wait_until;          /* WANDER: waiting for an offer until */
    uint32_t asked_at;            /* when the module last asked `asked` */
    uint32_t linger_until;        /* WANDER: standing by a structure, asking again, until */
    uint32_t pend_until;          /* APPROACH or a port lock: deadline */
    uint32_t res_until;           /* growth point: reservation deadline */
    uint32_t next_edge;           /* DOCKED: next rule attempt */
    uint32_t next_asa;            /* seed: next ASA broadcast */
    uint32_t next_claim;          /* seed: next claim broadcast */
    int32_t size;                 /* seed: the structure's size */
    int32_t best;                 /* seed: the largest size it had */
    uint32_t stall_until;         /* seed: decompose unless the structure outgrows `best` by then */
    int32_t claim_x[GGC_CLAIMS];  /* the seeds heard of, and when (claim_t 0: empty) */
    int32_t claim_y[GGC_CLAIMS];
    uint32_t claim_t[GGC_CLAIMS];
    uint32_t id;
    uint32_t asked;               /* the module last asked to dock */
    uint32_t relay_src;           /* the requester of the last request relayed (with relay_seq: */
                                  /* duplicates are dropped) */
    uint32_t pend_partner;        /* APPROACH: the growth point */
    uint32_t res_for;             /* growth point: the requester the reserved port is for */
    uint32_t hold_by;             /* the pilot this module holds still for (itself when piloting;
                                   * GGC_BROADCAST: none) */
    uint32_t hold_until;          /* a member's hold ends then unless released before */
    uint32_t next_join;           /* a docked module whose state has a join: next try at piloting */
    uint16_t state;
    uint16_t seq;                 /* docking request sequence number */
    uint16_t relay_seq;
    uint16_t pend_entry;          /* the table entry of the pending rule */
    uint16_t res_entry;           /* growth point: its entry for the reserved port */
    uint16_t nb_state[4];         /* the neighbour's state at each port (GGC_NO_STATE: none) */
    uint8_t mode;
    uint8_t latched;              /* the connectors engaged at the last step */
    uint8_t pend;                 /* what is pending: GGC_PEND_* */
    uint8_t pend_port;            /* the own port of the pending rule */
    uint8_t res_port;             /* growth point: the reserved port (4: none) */
    uint8_t latch_tries;
    uint8_t seed;                 /* 1: this module started its structure */
    uint8_t complete;             /* 1: the target is complete */
    uint8_t leave_port;
    uint8_t started;              /* 0 until the first step */
    uint8_t joins;                /* 1: the rule set has a join (a construction of two structures) */
    uint8_t pilot;                /* GGC_PILOT_*: this module pilots its structure to a join */
    uint8_t hold_parent;          /* the port the pilot's HOLD came in by (4: the pilot itself) */
    uint8_t hold_wait;            /* bit p: the HELD answer still awaited from port p */
} ggc_module_t;

#define GGC_PEND_NONE 0u
#define GGC_PEND_JOIN 1u          /* approaching, to latch at pend_port */
#define GGC_PEND_INIT 2u          /* sent PROPOSE on pend_port */
#define GGC_PEND_COMMIT 3u        /* sent COMMIT on pend_port: apply at the next step */
#define GGC_PEND_RESP 4u          /* sent ACCEPT on pend_port: waiting for COMMIT */

#define GGC_PILOT_NONE 0u
#define GGC_PILOT_LOCK 1u         /* sent HOLD: waiting for every member's HELD */
#define GGC_PILOT_SEEK 2u         /* the structure holds: asking by radio for a join's offer */
#define GGC_PILOT_CARRY 3u        /* carrying the structure to the offered pose, to latch at pend_port */

/* The defaults docs/firmware.md lists. */
void ggc_default_config(ggc_config_t *cfg);

/* Start a module: its id (unique in the swarm, != GGC_BROADCAST), a seed for its random source
 * (from the HAL's entropy), the parameters. It starts free, wandering or stationary. */
void ggc_init(ggc_module_t *m, uint32_t id, uint32_t seed, const ggc_config_t *cfg);

/* One step: read the HAL's inputs, update the state, write the HAL's outputs. */
void ggc_step(ggc_module_t *m, const ggc_hal_in_t *in, ggc_hal_out_t *out);

/* Simulators: ggc_step for modules 0 .. n-1 of the three arrays (one call per step). */
void ggc_step_all(uint32_t n, ggc_module_t *m, const ggc_hal_in_t *in, ggc_hal_out_t *out);

/* Sizes of the three structs, for a simulator that lays out arrays of them. */
uint32_t ggc_sizeof_module(void);
uint32_t ggc_sizeof_in(void);
uint32_t ggc_sizeof_out(void);

#endif /* GGC_CONTROLLER_H */
"""

CONTROLLER_C = r"""/* The ggc module controller (docs/firmware.md). Freestanding C99: no heap, no globals, no
 * library calls; every integer type fixed-width. */

#include "ggc_controller.h"
#include "ggc_rules.h"

#define NO_PORT 4u
#define BIT(p) ((uint8_t)(1u << (p)))

typedef char ggc_assert_msg_size_[(sizeof(ggc_msg_t) == 28u) ? 1 : -1];

void ggc_default_config(ggc_config_t *cfg)
{
    cfg->wander_min = 5000u;
    cfg->wander_max = 20000u;
    cfg->stationary_min = 5000u;
    cfg->stationary_max = 20000u;
    cfg->offer_wait = 2000u;
    cfg->request_retry = 5000u;
    cfg->linger = 20000u;
    cfg->reserve_time = 70000u;
    cfg->approach_time = 60000u;
    cfg->lock_time = 2000u;
    cfg->edge_period = 2000u;
    cfg->msi = 0u;
    cfg->claim_period = 5000u;
    cfg->seed_gap = 1470u;
    cfg->stall_time = 900000u;
    cfg->arena_w = 0u;
    cfg->arena_h = 0u;
    cfg->destroy_odds = 2621u;
    cfg->mpp = 65535u;
    cfg->psplit = 0u;
    cfg->max_hops = 64u;
}

uint32_t ggc_sizeof_module(void) { return (uint32_t)sizeof(ggc_module_t); }
uint32_t ggc_sizeof_in(void) { return (uint32_t)sizeof(ggc_hal_in_t); }
uint32_t ggc_sizeof_out(void) { return (uint32_t)sizeof(ggc_hal_out_t); }

/* -- small helpers -------------------------------------------------------------------------- */

static uint32_t next_random(ggc_module_t *m)
{
    uint32_t x = m->rng;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    m->rng = x;
    return x;
}

/* Uniform in [0, 1) with 24 random bits (exact in float and double). */
static double uniform(ggc_module_t *m)
{
    return (double)(next_random(m) >> 8) * (1.0 / 16777216.0);
}

/* Uniform in [lo, hi]. */
static uint32_t between(ggc_module_t *m, uint32_t lo, uint32_t hi)
{
    return hi > lo ? lo + next_random(m) % (hi - lo + 1u) : lo;
}

/* Whether a 16-bit probability (of 65535) comes up. */
static int chance(ggc_module_t *m, uint16_t p)
{
    return p >= 65535u || (p > 0u && (uint16_t)(next_random(m) >> 16) < p);
}

static int after(uint32_t now, uint32_t t)
{
    return (int32_t)(now - t) >= 0;
}

static void put16(uint8_t *d, uint16_t v)
{
    d[0] = (uint8_t)(v & 0xFFu);
    d[1] = (uint8_t)(v >> 8);
}

static uint16_t get16(const uint8_t *d)
{
    return (uint16_t)((uint16_t)d[0] | (uint16_t)((uint16_t)d[1] << 8));
}

static void put32(uint8_t *d, uint32_t v)
{
    put16(d, (uint16_t)(v & 0xFFFFu));
    put16(d + 2, (uint16_t)(v >> 16));
}

static uint32_t get32(const uint8_t *d)
{
    return (uint32_t)get16(d) | ((uint32_t)get16(d + 2) << 16);
}

/* A message to send (dropped when the outbox is full: the protocol tolerates loss). */
static uint8_t *send(ggc_module_t *m, ggc_hal_out_t *out, uint8_t port, uint32_t dst, uint8_t type)
{
    ggc_msg_t *msg;
    uint8_t i;
    if (out->n_out >= GGC_OUTBOX_MAX) {
        return 0;
    }
    msg = &out->out[out->n_out];
    out->n_out = (uint8_t)(out->n_out + 1u);
    msg->src = m->id;
    msg->dst = dst;
    msg->port = port;
    msg->type = type;
    msg->reserved = 0u;
    for (i = 0; i < GGC_MSG_DATA; i++) {
        msg->data[i] = 0u;
    }
    return msg->data;
}

static void drive(ggc_hal_out_t *out, uint8_t cmd)
{
    out->drive_new = 1u;
    out->drive = cmd;
}

/* The orientation (world direction 0-3 of the N port) nearest the compass heading. */
static uint8_t orientation(int16_t heading)
{
    int32_t a = 1571 - (int32_t)heading;   /* clockwise from north, mrad */
    while (a < 0) {
        a += 6283;
    }
    while (a >= 6283) {
        a -= 6283;
    }
    return (uint8_t)(((a + 785) / 1571) & 3);
}

static void tell_state(ggc_module_t *m, ggc_hal_out_t *out, uint8_t ports)
{
    uint8_t p;
    uint8_t *d;
    for (p = 0; p < 4u; p++) {
        if ((ports & BIT(p)) && (d = send(m, out, p, GGC_BROADCAST, GGC_MSG_STATE)) != 0) {
            put16(d, m->state);
        }
    }
}

/* Send a flooded message on every engaged port but `except`. */
static void flood(ggc_module_t *m, ggc_hal_out_t *out, uint8_t type, uint8_t except, int16_t value)
{
    uint8_t p;
    uint8_t *d;
    for (p = 0; p < 4u; p++) {
        if (p != except && (m->latched & BIT(p)) && (d = send(m, out, p, GGC_BROADCAST, type)) != 0) {
            put16(d, (uint16_t)value);
        }
    }
}

static void become_free(ggc_module_t *m, ggc_hal_out_t *out, uint8_t mode, uint32_t now)
{
    m->mode = mode;
    m->pend = GGC_PEND_NONE;
    m->linger_until = 0u;
    m->seed = 0u;
    m->complete = 0u;
    if (mode == GGC_MODE_WANDER) {
        m->mode_until = now + between(m, m->cfg.wander_min, m->cfg.wander_max);
        drive(out, GGC_DRIVE_WANDER);
    } else if (mode == GGC_MODE_STATIONARY) {
        m->mode_until = now + between(m, m->cfg.stationary_min, m->cfg.stationary_max);
        drive(out, GGC_DRIVE_STOP);
    } else {
        out->port = m->leave_port;
        drive(out, GGC_DRIVE_LEAVE);
    }
}

static void note_applied(ggc_module_t *m, ggc_hal_out_t *out, unsigned e, uint8_t port)
{
    ggc_entry_t x = ggc_entry(e);
    m->state = (uint16_t)x.new_own;
    out->applied_rule = (uint16_t)x.rule;
    out->applied_role = x.role;
    out->applied_port = port;
    if (x.final) {
        m->complete = 1u;
    }
}

/* A rule applied through `port` (both sides run this in the same step). */
static void applied(ggc_module_t *m, ggc_hal_out_t *out, unsigned e, uint8_t port, uint32_t now)
{
    ggc_entry_t x = ggc_entry(e);
    uint8_t still = m->latched;
    note_applied(m, out, e, port);
    if (x.action == GGC_ACTION_DISCONNECT) {
        out->unlatch = (uint8_t)(out->unlatch | BIT(port));
        still = (uint8_t)(still & (uint8_t)~BIT(port));
        m->nb_state[port] = GGC_NO_STATE;
        if (m->state != GGC_FREE_STATE || still != 0u) {
            /* The side that stays tells its seed the structure shrank. */
            if (m->seed) {
                m->size -= 1;
            } else {
                flood(m, out, GGC_MSG_SIZE, port, -1);
            }
        }
    } else {
        m->nb_state[port] = (uint16_t)x.new_partner;
    }
    tell_state(m, out, still);
    if (x.final) {
        flood(m, out, GGC_MSG_COMPLETE, port, 0);
    }
    if (still == 0u && m->state == GGC_FREE_STATE) {
        m->leave_port = port;
        become_free(m, out, GGC_MODE_LEAVING, now);
    }
}

/* -- docking: requests, offers, the latch ------------------------------------------------- */

static int busy(const ggc_module_t *m)
{
    return m->pend != GGC_PEND_NONE || m->res_port != NO_PORT || m->hold_by != GGC_BROADCAST;
}

static int32_t absdiff(int32_t a, int32_t b)
{
    return a > b ? a - b : b - a;
}

/* Seed room: whether a target started here, this module playing side `role` of the seed rule
 * (its cells GGC_SEED<role>_WEST .. _NORTH round this module), keeps seed_gap from the walls
 * and from the targets of the seeds heard of (claims are compared with the same box). */
static int room_for_seed(const ggc_module_t *m, const ggc_hal_in_t *in, uint8_t role)
{
    const int32_t w = (int32_t)(role ? GGC_SEED1_WEST : GGC_SEED0_WEST);
    const int32_t e = (int32_t)(role ? GGC_SEED1_EAST : GGC_SEED0_EAST);
    const int32_t s = (int32_t)(role ? GGC_SEED1_SOUTH : GGC_SEED0_SOUTH);
    const int32_t n = (int32_t)(role ? GGC_SEED1_NORTH : GGC_SEED0_NORTH);
    const int32_t gap = (int32_t)m->cfg.seed_gap;
    uint8_t k;
    if (m->cfg.claim_period == 0u) {
        return 1;
    }
    if (m->cfg.arena_w != 0u && (in->x - w - gap < 0 || in->x + e + gap > (int32_t)m->cfg.arena_w
                                 || in->y - s - gap < 0 || in->y + n + gap > (int32_t)m->cfg.arena_h)) {
        return 0;
    }
    for (k = 0; k < GGC_CLAIMS; k++) {
        if (m->claim_t[k] != 0u && absdiff(m->claim_x[k], in->x) < w + e + gap
            && absdiff(m->claim_y[k], in->y) < s + n + gap) {
            return 0;
        }
    }
    return 1;
}

static void claim(ggc_module_t *m, ggc_hal_out_t *out, const ggc_hal_in_t *in)
{
    uint8_t *d;
    if (m->cfg.claim_period != 0u && (d = send(m, out, GGC_RADIO, GGC_BROADCAST, GGC_MSG_CLAIM)) != 0) {
        put32(d, (uint32_t)in->x);
        put32(d + 4, (uint32_t)in->y);
    }
}

static void on_claim(ggc_module_t *m, const ggc_hal_in_t *in, const ggc_msg_t *msg)
{
    int32_t x = (int32_t)get32(msg->data), y = (int32_t)get32(msg->data + 4);
    uint8_t k, slot = 0u;
    for (k = 0; k < GGC_CLAIMS; k++) {
        if (m->claim_t[k] != 0u && m->claim_x[k] == x && m->claim_y[k] == y) {
            slot = k;
            break;
        }
        if (m->claim_t[k] == 0u || m->claim_t[k] < m->claim_t[slot]) {
            slot = k;
        }
    }
    m->claim_x[slot] = x;
    m->claim_y[slot] = y;
    m->claim_t[slot] = in->now | 1u;
}

/* Serve a docking request from `who` in state `their`: reserve a port and offer it. */
static int offer(ggc_module_t *m, ggc_hal_out_t *out, const ggc_hal_in_t *in, uint32_t who, uint16_t their)
{
    unsigned b = ggc_first_entry((ggc_state_t)m->state), end = ggc_end_entry((ggc_state_t)m->state), i;
    double total = 0.0, acc = 0.0, u;
    int chosen = -1, dx = 0, dy = 0;
    unsigned o, partner_o = 0u;
    uint8_t *d;
    ggc_entry_t x;
    if (m->res_port != NO_PORT && m->res_for == who && m->pend == GGC_PEND_NONE) {
        /* The requester asks again: its offer was lost (or is late). Offer
         * the port it holds again rather than leave it reserved for nobody until res_until. */
        chosen = (int)m->res_entry;
    } else if (m->state >= GGC_NUM_STATES || busy(m) || m->complete || m->mode == GGC_MODE_DECOMPOSING) {
        return 0;
    }
    for (i = b; i < end && chosen < 0; i++) {
        x = ggc_entry(i);
        if (!x.connected && x.action == GGC_ACTION_CONNECT && x.partner == their && x.own_port < 4u
            && x.partner_port < 4u && !(m->latched & BIT(x.own_port))) {
            total += (double)x.weight;
        }
    }
    if (total <= 0.0 && chosen < 0) {
        return 0;
    }
    u = chosen < 0 ? uniform(m) * total : 0.0;
    for (i = b; i < end && chosen < 0; i++) {
        x = ggc_entry(i);
        if (!x.connected && x.action == GGC_ACTION_CONNECT && x.partner == their && x.own_port < 4u
            && x.partner_port < 4u && !(m->latched & BIT(x.own_port))) {
            acc += (double)x.weight;
            if (u < acc) {
                chosen = (int)i;
            }
        }
    }
    if (chosen < 0 || (m->mode == GGC_MODE_STATIONARY && !room_for_seed(m, in, ggc_entry((unsigned)chosen).role))) {
        return 0;
    }
    d = send(m, out, GGC_RADIO, who, GGC_MSG_DOCK_OFFER);
    if (d == 0) {
        return 0;
    }
    x = ggc_entry((unsigned)chosen);
    /* A free module squares up facing north before it offers; a docked one is square already. */
    o = m->mode == GGC_MODE_STATIONARY ? 0u : orientation(in->heading);
    (void)ggc_dock_pose(o, x.own_port, x.partner_port, &dx, &dy, &partner_o);
    put32(d, (uint32_t)(in->x + 1000 * (int32_t)dx));
    put32(d + 4, (uint32_t)(in->y + 1000 * (int32_t)dy));
    put16(d + 8, (uint16_t)x.rule);
    put16(d + 10, m->state);
    d[12] = x.role;
    d[13] = (uint8_t)partner_o;
    m->res_port = x.own_port;
    m->res_for = who;
    m->res_entry = (uint16_t)chosen;
    m->res_until = in->now + m->cfg.reserve_time;
    if (m->mode == GGC_MODE_STATIONARY) {
        out->goal_o = 0u;
        drive(out, GGC_DRIVE_HOLD);
        claim(m, out, in);     /* the room is taken while the seed is under way */
    }
    return 1;
}

/* Whether this module's state has a construction with a free module in state `their`. */
static int serves(const ggc_module_t *m, uint16_t their)
{
    unsigned i, end = ggc_end_entry((ggc_state_t)m->state);
    ggc_entry_t x;
    for (i = ggc_first_entry((ggc_state_t)m->state); i < end; i++) {
        x = ggc_entry(i);
        if (!x.connected && x.action == GGC_ACTION_CONNECT && x.partner == their) {
            return 1;
        }
    }
    return 0;
}

static void on_request(ggc_module_t *m, ggc_hal_out_t *out, const ggc_hal_in_t *in, const ggc_msg_t *msg)
{
    uint32_t who = get32(msg->data);
    uint16_t seq = get16(msg->data + 4), their = get16(msg->data + 6);
    uint8_t hops = msg->data[8], p;
    uint8_t *d;
    int free_here = m->mode == GGC_MODE_STATIONARY && m->latched == 0u;
    if (!(m->mode == GGC_MODE_DOCKED || free_here)) {
        return;
    }
    if (who == m->relay_src && seq == m->relay_seq) {
        return;
    }
    m->relay_src = who;
    m->relay_seq = seq;
    if (msg->data[9] != 0u) {
        /* A pilot's request (for a join), heard by radio by every module in range: a module of
         * a structure whose state fits offers; no one relays it or answers busy. */
        if (!free_here) {
            (void)offer(m, out, in, who, their);
        }
        return;
    }
    if (offer(m, out, in, who, their)) {
        return;
    }
    if (m->res_port != NO_PORT && m->res_for != who && serves(m, their)) {
        /* Busy with another requester's docking: the asker should not stand by here, where it
         * may be in that requester's way, but come back later. */
        (void)send(m, out, GGC_RADIO, who, GGC_MSG_DOCK_BUSY);
    }
    if (free_here || hops >= m->cfg.max_hops) {
        return;
    }
    for (p = 0; p < 4u; p++) {
        if (p != msg->port && (m->latched & BIT(p)) && (d = send(m, out, p, GGC_BROADCAST, GGC_MSG_DOCK_REQ)) != 0) {
            put32(d, who);
            put16(d + 4, seq);
            put16(d + 6, their);
            d[8] = (uint8_t)(hops + 1u);
        }
    }
}

static void cancel(ggc_module_t *m, ggc_hal_out_t *out, uint32_t to)
{
    (void)send(m, out, GGC_RADIO, to, GGC_MSG_DOCK_CANCEL);
}

static void pilot_offer(ggc_module_t *m, ggc_hal_out_t *out, const ggc_hal_in_t *in, const ggc_msg_t *msg);

static void on_offer(ggc_module_t *m, ggc_hal_out_t *out, const ggc_hal_in_t *in, const ggc_msg_t *msg)
{
    uint16_t rule = get16(msg->data + 8), their = get16(msg->data + 10);
    int e;
    ggc_entry_t x;
    if (m->pend == GGC_PEND_JOIN && m->pend_partner == msg->src) {
        return;   /* a second offer for the approach under way (it asked twice) */
    }
    if (m->pilot != GGC_PILOT_NONE) {
        pilot_offer(m, out, in, msg);
        return;
    }
    if (m->mode != GGC_MODE_WANDER || m->pend != GGC_PEND_NONE || m->latched != 0u) {
        cancel(m, out, msg->src);
        return;
    }
    e = ggc_accept((ggc_state_t)m->state, rule, msg->data[12], (ggc_state_t)their);
    if (e < 0 || (x = ggc_entry((unsigned)e)).own_port >= 4u) {
        cancel(m, out, msg->src);
        return;
    }
    m->mode = GGC_MODE_APPROACH;
    m->pend = GGC_PEND_JOIN;
    m->pend_entry = (uint16_t)e;
    m->pend_port = x.own_port;
    m->pend_partner = msg->src;
    m->pend_until = in->now + m->cfg.approach_time;
    m->latch_tries = 0u;
    out->goal_x = (int32_t)get32(msg->data);
    out->goal_y = (int32_t)get32(msg->data + 4);
    out->goal_o = msg->data[13];
    out->port = x.own_port;
    drive(out, GGC_DRIVE_GOTO);
}

static void give_up_approach(ggc_module_t *m, ggc_hal_out_t *out, uint32_t now)
{
    cancel(m, out, m->pend_partner);
    become_free(m, out, GGC_MODE_WANDER, now);
}


/* -- joins: a pilot carries its structure to another structure's offer -------------------- */

/* The longest a join attempt holds a structure: the lock, the search, the carry. */
static uint32_t hold_span(const ggc_module_t *m)
{
    return 2u * m->cfg.lock_time + m->cfg.linger + m->cfg.approach_time;
}

/* Whether this module's state has a join (a construction with a module of another structure)
 * at a free port with known ports. */
static int can_pilot(const ggc_module_t *m)
{
    unsigned i, end = ggc_end_entry((ggc_state_t)m->state);
    ggc_entry_t x;
    if (m->state == GGC_FREE_STATE) {
        return 0;
    }
    for (i = ggc_first_entry((ggc_state_t)m->state); i < end; i++) {
        x = ggc_entry(i);
        if (!x.connected && x.action == GGC_ACTION_CONNECT && x.partner != GGC_FREE_STATE && x.own_port < 4u
            && x.partner_port < 4u && !(m->latched & BIT(x.own_port))) {
            return 1;
        }
    }
    return 0;
}

/* Send a message naming `pilot` on every engaged port but `except`. */
static void flood_pilot(ggc_module_t *m, ggc_hal_out_t *out, uint8_t type, uint8_t except, uint32_t pilot)
{
    uint8_t p;
    uint8_t *d;
    for (p = 0; p < 4u; p++) {
        if (p != except && (m->latched & BIT(p)) && (d = send(m, out, p, GGC_BROADCAST, type)) != 0) {
            put32(d, pilot);
        }
    }
}

static void held_reply(ggc_module_t *m, ggc_hal_out_t *out, uint8_t port, uint32_t pilot, uint8_t ok)
{
    uint8_t *d = send(m, out, port, GGC_BROADCAST, GGC_MSG_HELD);
    if (d != 0) {
        put32(d, pilot);
        d[4] = ok;
    }
}

static void unhold(ggc_module_t *m)
{
    m->hold_by = GGC_BROADCAST;
    m->hold_wait = 0u;
    m->hold_parent = NO_PORT;
}

/* The pilot ends its attempt (joined or not): its structure is released, nothing else
 * changes (a join is applied only when the connector closes, on both sides at once). */
static void end_pilot(ggc_module_t *m, ggc_hal_out_t *out, uint8_t except)
{
    flood_pilot(m, out, GGC_MSG_RELEASE, except, m->id);
    m->pilot = GGC_PILOT_NONE;
    unhold(m);
}

static void abort_pilot(ggc_module_t *m, ggc_hal_out_t *out, uint32_t now)
{
    if (m->pend == GGC_PEND_JOIN) {
        cancel(m, out, m->pend_partner);
        m->pend = GGC_PEND_NONE;
    }
    if (m->pilot == GGC_PILOT_CARRY) {
        drive(out, GGC_DRIVE_STOP);
    }
    end_pilot(m, out, NO_PORT);
    m->next_join = now + between(m, 0u, 2u * m->cfg.linger);
}

/* A docked module whose state has a join locks its structure: HOLD floods over the latched
 * ports, and every member answers HELD towards the pilot once all beyond it hold. */
static void start_pilot(ggc_module_t *m, ggc_hal_out_t *out, uint32_t now)
{
    m->pilot = GGC_PILOT_LOCK;
    m->hold_by = m->id;
    m->hold_parent = NO_PORT;
    m->hold_wait = m->latched;
    m->pend_until = now + m->cfg.lock_time;
    flood_pilot(m, out, GGC_MSG_HOLD, NO_PORT, m->id);
}

static void on_hold(ggc_module_t *m, ggc_hal_out_t *out, const ggc_msg_t *msg, uint32_t now)
{
    uint32_t pilot = get32(msg->data);
    uint8_t p = msg->port;
    if (m->hold_by == pilot) {
        held_reply(m, out, p, pilot, 1u);    /* reached again round a cycle: nothing beyond */
        return;
    }
    if (busy(m) || m->complete || m->mode != GGC_MODE_DOCKED) {
        held_reply(m, out, p, pilot, 0u);    /* in a handshake, a reservation or another hold */
        return;
    }
    m->hold_by = pilot;
    m->hold_parent = p;
    m->hold_until = now + hold_span(m);
    m->hold_wait = (uint8_t)(m->latched & (uint8_t)~BIT(p));
    flood_pilot(m, out, GGC_MSG_HOLD, p, pilot);
    if (m->hold_wait == 0u) {
        held_reply(m, out, p, pilot, 1u);
    }
}

/* The lock failed beyond this module (a refusal, a vanished member): the pilot gives up. */
static void hold_failed(ggc_module_t *m, ggc_hal_out_t *out, uint32_t now)
{
    m->hold_wait = 0u;
    if (m->pilot == GGC_PILOT_LOCK) {
        abort_pilot(m, out, now);
    } else if (m->hold_parent < 4u) {
        held_reply(m, out, m->hold_parent, m->hold_by, 0u);
    }
}

static void on_held(ggc_module_t *m, ggc_hal_out_t *out, const ggc_msg_t *msg, uint32_t now)
{
    uint8_t p = msg->port;
    if (m->hold_by != get32(msg->data) || !(m->hold_wait & BIT(p))) {
        return;
    }
    if (msg->data[4] == 0u) {
        hold_failed(m, out, now);
        return;
    }
    m->hold_wait = (uint8_t)(m->hold_wait & (uint8_t)~BIT(p));
    if (m->hold_wait != 0u) {
        return;
    }
    if (m->pilot == GGC_PILOT_LOCK) {
        /* Every member holds: ask by radio for an offer. */
        m->pilot = GGC_PILOT_SEEK;
        m->pend_until = now + m->cfg.linger;
        m->wait_until = now;
    } else if (m->hold_parent < 4u) {
        held_reply(m, out, m->hold_parent, m->hold_by, 1u);
    }
}

static void on_release(ggc_module_t *m, ggc_hal_out_t *out, const ggc_msg_t *msg)
{
    uint32_t pilot = get32(msg->data);
    if (m->hold_by == pilot && m->pilot == GGC_PILOT_NONE) {
        unhold(m);
        flood_pilot(m, out, GGC_MSG_RELEASE, msg->port, pilot);
    }
}

/* An offer to a pilot: taken while it seeks, declined otherwise. */
static void pilot_offer(ggc_module_t *m, ggc_hal_out_t *out, const ggc_hal_in_t *in, const ggc_msg_t *msg)
{
    uint16_t rule = get16(msg->data + 8), their = get16(msg->data + 10);
    int e = -1;
    ggc_entry_t x;
    if (m->pilot == GGC_PILOT_SEEK) {
        e = ggc_accept((ggc_state_t)m->state, rule, msg->data[12], (ggc_state_t)their);
    }
    if (e < 0 || (x = ggc_entry((unsigned)e)).own_port >= 4u || x.connected || (m->latched & BIT(x.own_port))) {
        cancel(m, out, msg->src);
        return;
    }
    m->pilot = GGC_PILOT_CARRY;
    m->pend = GGC_PEND_JOIN;
    m->pend_entry = (uint16_t)e;
    m->pend_port = x.own_port;
    m->pend_partner = msg->src;
    m->pend_until = in->now + m->cfg.approach_time;
    m->latch_tries = 0u;
    out->goal_x = (int32_t)get32(msg->data);
    out->goal_y = (int32_t)get32(msg->data + 4);
    out->goal_o = msg->data[13];
    out->port = x.own_port;
    drive(out, GGC_DRIVE_CARRY);
}

/* The pilot's step: the lock's and the search's deadlines, the requests, the carry, the latch. */
static void pilot_step(ggc_module_t *m, ggc_hal_out_t *out, const ggc_hal_in_t *in)
{
    uint8_t *d;
    if (m->pilot == GGC_PILOT_CARRY) {
        if (out->drive_new != 0u) {
            return;                 /* the carry starts at this step: its status is not in yet */
        }
        if (after(in->now, m->pend_until) || in->drive_status == GGC_STATUS_FAILED) {
            abort_pilot(m, out, in->now);
        } else if (in->drive_status == GGC_STATUS_DONE) {
            if (!(in->contact & BIT(m->pend_port)) || m->latch_tries >= 5u) {
                abort_pilot(m, out, in->now);
            } else {
                out->latch = BIT(m->pend_port);
                m->latch_tries = (uint8_t)(m->latch_tries + 1u);
            }
        }
        return;
    }
    if (after(in->now, m->pend_until)) {
        abort_pilot(m, out, in->now);   /* no lock, or no offer, in time */
        return;
    }
    if (m->pilot == GGC_PILOT_SEEK && after(in->now, m->wait_until)
        && (d = send(m, out, GGC_RADIO, GGC_BROADCAST, GGC_MSG_DOCK_REQ)) != 0) {
        m->seq = (uint16_t)(m->seq + 1u);
        put32(d, m->id);
        put16(d + 4, m->seq);
        put16(d + 6, m->state);
        d[8] = 0u;
        d[9] = 1u;                  /* a pilot asks: not relayed */
        m->wait_until = in->now + m->cfg.offer_wait;
    }
}

/* -- rules between docked modules: the port handshake ------------------------------------- */

static void try_edge_rule(ggc_module_t *m, ggc_hal_out_t *out, uint32_t now)
{
    unsigned b = ggc_first_entry((ggc_state_t)m->state), end = ggc_end_entry((ggc_state_t)m->state), i;
    int decomposing = m->mode == GGC_MODE_DECOMPOSING;
    double total = 0.0, acc = 0.0, u;
    int chosen = -1;
    uint8_t p, *d;
    ggc_entry_t x;
    for (i = b; i < end; i++) {
        x = ggc_entry(i);
        if (x.connected && (!decomposing || x.reversal)) {
            total += (double)x.weight;
        }
    }
    if (total <= 0.0) {
        m->next_edge = now + m->cfg.edge_period;
        return;
    }
    /* Each side tries at a rate proportional to the weights it may choose from: a rule of
     * weight w fires at w / edge_period per pair, on average. */
    m->next_edge = now + between(m, 0u, (uint32_t)(4.0 * (double)m->cfg.edge_period / total));
    u = uniform(m) * total;
    for (i = b; i < end && chosen < 0; i++) {
        x = ggc_entry(i);
        if (x.connected && (!decomposing || x.reversal)) {
            acc += (double)x.weight;
            if (u < acc) {
                chosen = (int)i;
            }
        }
    }
    if (chosen < 0) {
        return;
    }
    x = ggc_entry((unsigned)chosen);
    if (x.action == GGC_ACTION_DISCONNECT && !decomposing && !chance(m, m->cfg.destroy_odds)) {
        return;
    }
    for (p = 0; p < 4u; p++) {
        if ((m->latched & BIT(p)) && m->nb_state[p] == x.partner && (x.own_port >= 4u || x.own_port == p)) {
            d = send(m, out, p, GGC_BROADCAST, GGC_MSG_PROPOSE);
            if (d == 0) {
                return;
            }
            put16(d, (uint16_t)x.rule);
            put16(d + 2, m->state);
            d[4] = x.role;
            m->pend = GGC_PEND_INIT;
            m->pend_entry = (uint16_t)chosen;
            m->pend_port = p;
            m->pend_until = now + m->cfg.lock_time;
            return;
        }
    }
}

static void on_propose(ggc_module_t *m, ggc_hal_out_t *out, const ggc_msg_t *msg, uint32_t now)
{
    uint16_t rule = get16(msg->data), their = get16(msg->data + 2);
    uint8_t p = msg->port;
    int e = -1;
    ggc_entry_t x;
    if (!busy(m) && !m->complete && (m->mode == GGC_MODE_DOCKED || m->mode == GGC_MODE_DECOMPOSING)) {
        e = ggc_accept((ggc_state_t)m->state, rule, msg->data[4], (ggc_state_t)their);
        if (e >= 0) {
            x = ggc_entry((unsigned)e);
            if (!x.connected || (x.own_port < 4u && x.own_port != p)) {
                e = -1;
            }
        }
    }
    if (e < 0) {
        (void)send(m, out, p, GGC_BROADCAST, GGC_MSG_REFUSE);
        return;
    }
    if (send(m, out, p, GGC_BROADCAST, GGC_MSG_ACCEPT) == 0) {
        return;
    }
    m->pend = GGC_PEND_RESP;
    m->pend_entry = (uint16_t)e;
    m->pend_port = p;
    m->pend_until = now + m->cfg.lock_time;
}

/* -- ASA ------------------------------------------------------------------------------------ */

/* The seed learnt its structure's size: a new largest size restarts the stall clock. */
static void grown(ggc_module_t *m, uint32_t now)
{
    if (m->size > m->best) {
        m->best = m->size;
        m->stall_until = now + m->cfg.stall_time;
    }
}

static void start_decomposing(ggc_module_t *m, ggc_hal_out_t *out, uint8_t except)
{
    if (m->mode != GGC_MODE_DOCKED || m->complete || m->hold_by != GGC_BROADCAST) {
        return;                     /* a held structure moves as it is (see docs/firmware.md) */
    }
    m->mode = GGC_MODE_DECOMPOSING;
    flood(m, out, GGC_MSG_DECOMPOSE, except, 0);
}

static void on_asa(ggc_module_t *m, ggc_hal_out_t *out, const ggc_msg_t *msg)
{
    int32_t theirs = (int32_t)get32(msg->data);
    if (!m->seed || m->size < 2 || m->mode != GGC_MODE_DOCKED || m->complete || msg->src == m->id) {
        return;
    }
    if (!chance(m, m->cfg.mpp)) {
        return;
    }
    if (theirs > m->size || (theirs == m->size && chance(m, m->cfg.psplit))) {
        start_decomposing(m, out, NO_PORT);
    }
}

/* -- the step ------------------------------------------------------------------------------ */

void ggc_init(ggc_module_t *m, uint32_t id, uint32_t seed, const ggc_config_t *cfg)
{
    uint8_t p;
    unsigned e;
    ggc_entry_t x;
    m->cfg = *cfg;
    m->rng = seed ^ 0x9E3779B9u;
    if (m->rng == 0u) {
        m->rng = 1u;
    }
    (void)next_random(m);
    m->last_now = 0u;
    m->mode_until = m->wait_until = m->asked_at = m->pend_until = m->res_until = 0u;
    m->linger_until = 0u;
    m->next_edge = m->next_asa = m->next_claim = 0u;
    for (p = 0; p < GGC_CLAIMS; p++) {
        m->claim_x[p] = m->claim_y[p] = 0;
        m->claim_t[p] = 0u;
    }
    m->size = 1;
    m->best = 1;
    m->stall_until = 0u;
    m->id = id;
    m->state = GGC_FREE_STATE;
    m->asked = GGC_BROADCAST;
    m->seq = 0u;
    m->relay_src = GGC_BROADCAST;
    m->relay_seq = 0u;
    m->pend_partner = GGC_BROADCAST;
    m->pend_entry = 0u;
    m->res_for = GGC_BROADCAST;
    m->res_entry = 0u;
    for (p = 0; p < 4u; p++) {
        m->nb_state[p] = GGC_NO_STATE;
    }
    m->mode = (uint8_t)((next_random(m) & 1u) ? GGC_MODE_WANDER : GGC_MODE_STATIONARY);
    m->latched = 0u;
    m->pend = GGC_PEND_NONE;
    m->pend_port = NO_PORT;
    m->res_port = NO_PORT;
    m->latch_tries = 0u;
    m->seed = 0u;
    m->complete = 0u;
    m->leave_port = 0u;
    m->started = 0u;
    m->hold_by = GGC_BROADCAST;
    m->hold_until = 0u;
    m->next_join = 0u;
    m->pilot = GGC_PILOT_NONE;
    m->hold_parent = NO_PORT;
    m->hold_wait = 0u;
    m->joins = 0u;
    for (e = 0u; e < GGC_NUM_ENTRIES; e++) {
        x = ggc_entry(e);
        if (!x.connected && x.action == GGC_ACTION_CONNECT && x.own != GGC_FREE_STATE
            && x.partner != GGC_FREE_STATE) {
            m->joins = 1u;
        }
    }
}

static void latch_events(ggc_module_t *m, ggc_hal_out_t *out, const ggc_hal_in_t *in)
{
    uint8_t newly = (uint8_t)(in->latched & (uint8_t)~m->latched);
    uint8_t gone = (uint8_t)(m->latched & (uint8_t)~in->latched);
    uint8_t p;
    int was_free = m->mode != GGC_MODE_DOCKED && m->mode != GGC_MODE_DECOMPOSING;
    m->latched = in->latched;
    for (p = 0; p < 4u; p++) {
        if (gone & BIT(p)) {
            m->nb_state[p] = GGC_NO_STATE;
            if (m->hold_wait & BIT(p)) {
                hold_failed(m, out, in->now);   /* a member vanished before it answered */
            }
            if ((m->pend == GGC_PEND_INIT || m->pend == GGC_PEND_RESP || m->pend == GGC_PEND_COMMIT)
                && m->pend_port == p) {
                m->pend = GGC_PEND_NONE;   /* the partner vanished: nothing was applied */
            }
        }
    }
    for (p = 0; p < 4u; p++) {
        if (!(newly & BIT(p))) {
            continue;
        }
        if (m->pend == GGC_PEND_JOIN && m->pend_port == p) {
            /* The connector closed with the growth point's consent: the rule is applied. */
            m->pend = GGC_PEND_NONE;
            m->mode = GGC_MODE_DOCKED;
            m->next_edge = in->now + between(m, 0u, 2u * m->cfg.edge_period);
            applied(m, out, m->pend_entry, p, in->now);
            if (m->pilot != GGC_PILOT_NONE) {
                end_pilot(m, out, p);   /* joined: the pilot's structure is released */
            }
        } else if (m->res_port == p) {
            m->res_port = NO_PORT;
            if (was_free) {
                m->mode = GGC_MODE_DOCKED;
                m->seed = 1u;
                m->size = 2;
                m->best = 1;
                grown(m, in->now);
                m->next_asa = in->now + m->cfg.msi;
                m->next_edge = in->now + between(m, 0u, 2u * m->cfg.edge_period);
            } else if (m->seed) {
                m->size += 1;
                grown(m, in->now);
            } else {
                flood(m, out, GGC_MSG_SIZE, p, 1);
            }
            applied(m, out, m->res_entry, p, in->now);
        } else {
            out->unlatch = (uint8_t)(out->unlatch | BIT(p));   /* not agreed: open it again */
        }
    }
    if (gone != 0u && m->pilot != GGC_PILOT_NONE) {
        /* The structure changed under its pilot (after a join that closed at this step, which
         * both sides apply now, the pilot is done already): give up, nothing applied. */
        abort_pilot(m, out, in->now);
    }
    if (gone != 0u && m->latched == 0u && (m->mode == GGC_MODE_DOCKED || m->mode == GGC_MODE_DECOMPOSING)
        && out->applied_rule == 0u) {
        /* Every neighbour vanished: alone again. A free-state module drives off. */
        if (m->state == GGC_FREE_STATE) {
            for (p = 0; p < 4u; p++) {
                if (gone & BIT(p)) {
                    m->leave_port = p;
                }
            }
            become_free(m, out, GGC_MODE_LEAVING, in->now);
        } else if (m->mode == GGC_MODE_DECOMPOSING) {
            m->mode = GGC_MODE_DOCKED;
        }
    }
}

static void on_message(ggc_module_t *m, ggc_hal_out_t *out, const ggc_hal_in_t *in, const ggc_msg_t *msg)
{
    uint8_t p = msg->port;
    int wired = p < 4u && (m->latched & BIT(p));
    if (p == GGC_RADIO && msg->dst != m->id && msg->dst != GGC_BROADCAST) {
        return;
    }
    if (p < 4u && !wired) {
        return;
    }
    switch (msg->type) {
    case GGC_MSG_STATE:
        m->nb_state[p] = get16(msg->data);
        break;
    case GGC_MSG_DOCK_REQ:
        on_request(m, out, in, msg);
        break;
    case GGC_MSG_DOCK_OFFER:
        on_offer(m, out, in, msg);
        break;
    case GGC_MSG_DOCK_CANCEL:
        if (m->res_port != NO_PORT && m->res_for == msg->src) {
            m->res_port = NO_PORT;
        }
        if (m->pend == GGC_PEND_JOIN && m->pend_partner == msg->src) {
            give_up_approach(m, out, in->now);
        }
        break;
    case GGC_MSG_DOCK_BUSY:
        if (m->mode == GGC_MODE_WANDER && m->linger_until != 0u) {
            /* Stop standing by (it may stand where the growth point's joiner must pass) and
             * wander on; an offer from another growth point is still taken. */
            m->linger_until = 0u;
            m->wait_until = in->now + m->cfg.request_retry;
            drive(out, GGC_DRIVE_WANDER);
        }
        break;
    case GGC_MSG_PROPOSE:
        on_propose(m, out, msg, in->now);
        break;
    case GGC_MSG_ACCEPT:
        if (m->pend == GGC_PEND_INIT && m->pend_port == p
            && send(m, out, p, GGC_BROADCAST, GGC_MSG_COMMIT) != 0) {
            /* The COMMIT arrives at the next step if and only if the connector still holds:
             * both sides apply then, or neither does. */
            m->pend = GGC_PEND_COMMIT;
        }
        break;
    case GGC_MSG_REFUSE:
        if (m->pend == GGC_PEND_INIT && m->pend_port == p) {
            m->pend = GGC_PEND_NONE;
        }
        break;
    case GGC_MSG_COMMIT:
        if (m->pend == GGC_PEND_RESP && m->pend_port == p) {
            m->pend = GGC_PEND_NONE;
            applied(m, out, m->pend_entry, p, in->now);
        }
        break;
    case GGC_MSG_SIZE:
        if (m->seed) {
            m->size += (int32_t)(int16_t)get16(msg->data);
            grown(m, in->now);
        } else {
            flood(m, out, GGC_MSG_SIZE, p, (int16_t)get16(msg->data));
        }
        break;
    case GGC_MSG_ASA:
        on_asa(m, out, msg);
        break;
    case GGC_MSG_DECOMPOSE:
        start_decomposing(m, out, p);
        break;
    case GGC_MSG_CLAIM:
        on_claim(m, in, msg);
        break;
    case GGC_MSG_HOLD:
        if (wired) {
            on_hold(m, out, msg, in->now);
        }
        break;
    case GGC_MSG_HELD:
        if (wired) {
            on_held(m, out, msg, in->now);
        }
        break;
    case GGC_MSG_RELEASE:
        if (wired) {
            on_release(m, out, msg);
        }
        break;
    case GGC_MSG_COMPLETE:
        if (!m->complete) {
            m->complete = 1u;
            flood(m, out, GGC_MSG_COMPLETE, p, 0);
        }
        break;
    default:
        break;
    }
}

static void look(ggc_module_t *m, ggc_hal_out_t *out, const ggc_hal_in_t *in)
{
    uint8_t k, pass, *d;
    unsigned b = ggc_first_entry((ggc_state_t)m->state), end = ggc_end_entry((ggc_state_t)m->state), i;
    int can_join = 0, can_seed = 0;
    ggc_entry_t x;
    if (m->wait_until != 0u && !after(in->now, m->wait_until)) {
        return;
    }
    for (i = b; i < end; i++) {
        x = ggc_entry(i);
        if (!x.connected && x.action == GGC_ACTION_CONNECT) {
            can_join = 1;
            if (x.partner == GGC_FREE_STATE) {
                can_seed = 1;
            }
        }
    }
    if (!can_join) {
        return;
    }
    if (m->linger_until != 0u) {
        if (after(in->now, m->linger_until)) {
            m->linger_until = 0u;      /* no offer came: wander on */
            drive(out, GGC_DRIVE_WANDER);
        } else if ((d = send(m, out, GGC_RADIO, m->asked, GGC_MSG_DOCK_REQ)) != 0) {
            m->seq = (uint16_t)(m->seq + 1u);
            put32(d, m->id);
            put16(d + 4, m->seq);
            put16(d + 6, m->state);
            d[8] = 0u;
            m->wait_until = in->now + m->cfg.offer_wait;
            return;
        }
    }
    /* A module of a structure first (the request is relayed to its growth point), else a
     * free one (a seed), nearest first. */
    for (pass = 0; pass < 2; pass++) {
        for (k = 0; k < in->n_seen && k < GGC_SEEN_MAX; k++) {
            const ggc_sighting_t *s = &in->seen[k];
            int st = ggc_state_of_rgb(s->rgb);
            if (st < 0 || (pass == 0) != (st != (int)GGC_FREE_STATE) || (st == (int)GGC_FREE_STATE && !can_seed)) {
                continue;
            }
            if (s->id == m->asked && !after(in->now, m->asked_at + m->cfg.request_retry)) {
                continue;
            }
            d = send(m, out, GGC_RADIO, s->id, GGC_MSG_DOCK_REQ);
            if (d == 0) {
                return;
            }
            m->seq = (uint16_t)(m->seq + 1u);
            put32(d, m->id);
            put16(d + 4, m->seq);
            put16(d + 6, m->state);
            d[8] = 0u;
            m->asked = s->id;
            m->asked_at = in->now;
            m->wait_until = in->now + m->cfg.offer_wait;
            if (pass == 0 && m->cfg.linger != 0u) {
                /* By a structure: stand still and ask again until a growth point answers. */
                m->linger_until = in->now + m->cfg.linger;
                drive(out, GGC_DRIVE_STOP);
            }
            return;
        }
    }
}

void ggc_step(ggc_module_t *m, const ggc_hal_in_t *in, ggc_hal_out_t *out)
{
    uint8_t k, *d;
    out->n_out = 0u;
    out->drive_new = 0u;
    out->latch = out->arm = out->unlatch = 0u;
    out->applied_rule = 0u;
    out->applied_role = 0u;
    out->applied_port = NO_PORT;
    if (!m->started) {
        m->started = 1u;
        become_free(m, out, m->mode, in->now);
    }
    latch_events(m, out, in);
    if (m->pend == GGC_PEND_COMMIT) {
        /* Sent COMMIT at the last step and the connector still holds: it arrived, apply. */
        m->pend = GGC_PEND_NONE;
        applied(m, out, m->pend_entry, m->pend_port, in->now);
    }
    for (k = 0; k < in->n_in && k < GGC_INBOX_MAX; k++) {
        on_message(m, out, in, &in->in[k]);
    }
    if ((m->pend == GGC_PEND_INIT || m->pend == GGC_PEND_RESP) && after(in->now, m->pend_until)) {
        m->pend = GGC_PEND_NONE;   /* the handshake timed out before any commit: nothing applied */
    }
    if (m->res_port != NO_PORT && after(in->now, m->res_until)) {
        m->res_port = NO_PORT;
    }
    if (m->hold_by != GGC_BROADCAST && m->pilot == GGC_PILOT_NONE && after(in->now, m->hold_until)) {
        unhold(m);                  /* no RELEASE came (lost with the pilot): hold no longer */
    }
    for (k = 0; k < GGC_CLAIMS; k++) {
        if (m->claim_t[k] != 0u && after(in->now, m->claim_t[k] + 3u * m->cfg.claim_period)) {
            m->claim_t[k] = 0u;   /* not heard again: the seed is gone */
        }
    }
    switch (m->mode) {
    case GGC_MODE_WANDER:
    case GGC_MODE_STATIONARY:
        if (m->res_port != NO_PORT) {
            break;                  /* a would-be seed holds still for its joiner */
        }
        if (after(in->now, m->mode_until)) {
            become_free(m, out, m->mode == GGC_MODE_WANDER ? GGC_MODE_STATIONARY : GGC_MODE_WANDER, in->now);
        } else if (m->mode == GGC_MODE_WANDER) {
            look(m, out, in);
        }
        break;
    case GGC_MODE_APPROACH:
        if (after(in->now, m->pend_until) || in->drive_status == GGC_STATUS_FAILED) {
            give_up_approach(m, out, in->now);
        } else if (in->drive_status == GGC_STATUS_DONE) {
            if (!(in->contact & BIT(m->pend_port)) || m->latch_tries >= 5u) {
                give_up_approach(m, out, in->now);
            } else {
                out->latch = BIT(m->pend_port);
                m->latch_tries = (uint8_t)(m->latch_tries + 1u);
            }
        }
        break;
    case GGC_MODE_DOCKED:
    case GGC_MODE_DECOMPOSING:
        if (m->seed && m->cfg.claim_period != 0u && after(in->now, m->next_claim)) {
            m->next_claim = in->now + m->cfg.claim_period;
            claim(m, out, in);
        }
        if (m->seed && m->cfg.stall_time != 0u && m->mode == GGC_MODE_DOCKED && !m->complete
            && after(in->now, m->stall_until)) {
            /* Stalled: no larger than it was stall_time ago (two structures that hold every
             * module between them shed and regain their tips, neither finishing). Decompose,
             * as under ASA, and free the modules for the other. */
            start_decomposing(m, out, NO_PORT);
        }
        if (m->seed && m->cfg.msi != 0u && after(in->now, m->next_asa)) {
            m->next_asa = in->now + m->cfg.msi;
            if (m->size >= 2 && !m->complete && m->mode == GGC_MODE_DOCKED
                && (d = send(m, out, GGC_RADIO, GGC_BROADCAST, GGC_MSG_ASA)) != 0) {
                put32(d, (uint32_t)m->size);
            }
        }
        if (m->pilot != GGC_PILOT_NONE) {
            pilot_step(m, out, in);
        } else if (m->joins && m->mode == GGC_MODE_DOCKED && !busy(m) && !m->complete && m->latched != 0u
                   && after(in->now, m->next_join) && can_pilot(m)) {
            start_pilot(m, out, in->now);
        }
        if (!busy(m) && !m->complete && m->latched != 0u && after(in->now, m->next_edge)) {
            try_edge_rule(m, out, in->now);
        }
        break;
    case GGC_MODE_LEAVING:
        if (in->drive_status != GGC_STATUS_BUSY && out->drive_new == 0u) {
            become_free(m, out, GGC_MODE_WANDER, in->now);
        }
        break;
    default:
        break;
    }
    if (m->res_port != NO_PORT) {
        out->arm = BIT(m->res_port);
    }
    m->last_now = in->now;
    out->state = m->state;
    out->mode = m->mode;
    out->led = ggc_led_rgb((ggc_state_t)m->state);
    out->camera = m->mode == GGC_MODE_WANDER ? 1u : 0u;
}

void ggc_step_all(uint32_t n, ggc_module_t *m, const ggc_hal_in_t *in, ggc_hal_out_t *out)
{
    uint32_t i;
    for (i = 0; i < n; i++) {
        ggc_step(&m[i], &in[i], &out[i]);
    }
}
"""

#: The files by name.
SOURCES = {"ggc_hal.h": HAL_H, "ggc_controller.h": CONTROLLER_H, "ggc_controller.c": CONTROLLER_C}
