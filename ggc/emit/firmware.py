"""Per-module firmware tables: C99 (``ggc_rules.h`` / ``ggc_rules.c``), ``firmware.json`` and the
size report ``size.txt`` (docs/firmware.md).

Every module carries the whole rule set and acts on it locally (the thesis's Chapter 4). The
tables are indexed by a module's *own* state: the entries of state ``s`` are the rows
``first[s] .. first[s+1]-1``, one per (rule, side) whose left-hand side holds ``s`` on that side,
in rule order and side 0 before side 1 — the order and the cumulative-weight choice of the
thesis scheduler (docs/semantics.md §4), so that a module choosing with a uniform ``u`` picks exactly
the rule the well-mixed simulation picks with the same ``u``.

The C is freestanding C99: no dynamic memory, no library calls beyond ``<stdint.h>``, tables
``static const`` in struct-of-arrays form (no padding, so the byte count in the size report is
exact). :func:`build_tables` makes the tables, :func:`convert` writes their files, and
:func:`well_mixed_trajectory` is a Python reference stepper over the same tables.
"""

from __future__ import annotations

import colorsys
import json
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from ggc.diagnostics import Diagnostic, GgcError
from ggc.emit._controller import SOURCES as CONTROLLER_SOURCES
from ggc.emit._header import comment, generator, header, header_lines
from ggc.errorcodes import FIRMWARE_TOO_LARGE
from ggc.layout.model import Layout
from ggc.model.tables import FREE_CODE, rule_tables
from ggc.ports import PORTS
from ggc.rules.ir import Rule, RuleKind, RuleSet
from ggc.version import __version__

__all__ = [
    "FORMAT",
    "ACTIONS",
    "Entry",
    "FirmwareTables",
    "build_tables",
    "convert",
    "Event",
    "well_mixed_trajectory",
]

FORMAT = "ggc-firmware/1"
#: Action codes, as in the C enum.
ACTIONS = ("none", "connect", "disconnect")
_ACTION_OF = {RuleKind.COMMUNICATE: 0, RuleKind.CONSTRUCT: 1, RuleKind.DESTROY: 2}
PORT_NONE = 15

# Flag bits of an entry; bit 0 is the role itself (the C runtime tests the same masks).
F_CONNECTED = 0x02
F_ACTION_SHIFT = 2
F_REVERSAL = 0x10
F_FINAL = 0x20


@dataclass(frozen=True, slots=True)
class Entry:
    """One row: what a module in state ``own`` may do under rule ``rule`` as side ``role``."""

    own: int
    rule: int
    role: int
    partner: int
    connected: bool
    new_own: int
    new_partner: int
    action: int
    own_port: int
    partner_port: int
    weight: float | int
    reversal: bool
    final: bool

    @property
    def flags(self) -> int:
        return (self.role | (F_CONNECTED if self.connected else 0) | (self.action << F_ACTION_SHIFT)
                | (F_REVERSAL if self.reversal else 0) | (F_FINAL if self.final else 0))

    @property
    def ports(self) -> int:
        return self.own_port | (self.partner_port << 4)


@dataclass(frozen=True, slots=True)
class FirmwareTables:
    target: str
    labels: tuple[str, ...]
    free: int
    led: tuple[tuple[int, int, int], ...]
    first: tuple[int, ...]
    entries: tuple[Entry, ...]
    n_rules: int
    max_rule: int
    source: str | None
    #: Whether the ports come from a grid layout (else: only the annotated ones).
    laid_out: bool
    #: How far the target's cells reach west, east, south and north of the centre of a seed
    #: module playing side 0 and side 1 of the seed rule (1/1000 of a side, cell edges
    #: included; the largest over several seed rules): the room a seed claims. Zeros without a
    #: layout.
    seed_box: tuple[tuple[int, int, int, int], tuple[int, int, int, int]] = ((0, 0, 0, 0), (0, 0, 0, 0))

    @property
    def integral_weights(self) -> bool:
        return all(float(e.weight).is_integer() for e in self.entries)

    def ctype(self, what: str) -> tuple[str, int]:
        """The C type and its size in bytes of a table column."""
        def unsigned(limit: int) -> tuple[str, int]:
            if limit <= 0xFF:
                return "uint8_t", 1
            if limit <= 0xFFFF:
                return "uint16_t", 2
            return "uint32_t", 4

        if what == "state":
            return unsigned(len(self.labels) - 1)
        if what == "rule":
            return unsigned(self.max_rule)
        if what == "index":
            return unsigned(len(self.entries))
        if what == "weight":
            if self.integral_weights and all(e.weight <= 0xFFFF for e in self.entries):
                return unsigned(max((int(e.weight) for e in self.entries), default=1))
            return "double", 8
        raise KeyError(what)

    def sizes(self) -> dict[str, int]:
        """Bytes of every table (exact: struct-of-arrays, no padding)."""
        e = len(self.entries)
        s = len(self.labels)
        st, rl, ix, wt = (self.ctype(x)[1] for x in ("state", "rule", "index", "weight"))
        return {
            "first": (s + 1) * ix,
            "led": 3 * s,
            "entry_rule": e * rl,
            "entry_partner": e * st,
            "entry_new_own": e * st,
            "entry_new_partner": e * st,
            "entry_flags": e,
            "entry_ports": e,
            "entry_weight": e * wt,
        }

    @property
    def table_bytes(self) -> int:
        return sum(self.sizes().values())


def _palette(n: int, free: int) -> tuple[tuple[int, int, int], ...]:
    """A distinct RGB colour per state: white for the free state, golden-angle hues for the
    others (value stepped down when 8-bit rounding makes two colours equal)."""
    seen: set[tuple[int, int, int]] = set()
    out: list[tuple[int, int, int]] = []
    k = 0
    for i in range(n):
        if i == free:
            rgb = (255, 255, 255)
        else:
            while True:
                h = (k * 0.6180339887498949) % 1.0
                v = 1.0 - 0.25 * ((k // 24) % 3)
                s = 1.0 - 0.3 * ((k // 72) % 3)
                r, g, b = colorsys.hsv_to_rgb(h, s, v)
                rgb = (round(r * 255), round(g * 255), round(b * 255))
                k += 1
                if rgb not in seen and rgb != (255, 255, 255):
                    break
        seen.add(rgb)
        out.append(rgb)
    return tuple(out)


def build_tables(rs: RuleSet, layout: Layout | None = None, source: str | None = None) -> FirmwareTables:
    """The firmware tables of ``rs``: the shared rule tables' rows (:mod:`ggc.model.tables`),
    each with the ports of its two modules. With a ``layout``, every rule that concerns a target
    edge gets the ports the layout gives that edge; without, only the annotated ports are known."""
    tables = rule_tables(rs)
    _check_widths(rs, tables.n_labels, source)
    edge_ports = layout.edge_ports() if layout is not None else {}

    def ports_of(r: Rule) -> tuple[str | None, str | None]:
        edge = r.provenance.edge
        return edge_ports[edge] if edge is not None and edge in edge_ports else r.ports

    def port_code(port: str | None) -> int:
        return PORTS.index(port) if port in PORTS else PORT_NONE

    ports = [ports_of(r) for r in rs.rules]
    first = [0]
    entries: list[Entry] = []
    for rows in tables.sides:  # a state's rows in rule order, side 0 first
        for s in rows:
            r = rs.rules[s.rule]
            entries.append(Entry(
                own=s.own, rule=r.id, role=s.side, partner=s.partner, connected=r.lhs_connected,
                new_own=s.new_own, new_partner=s.new_partner, action=_ACTION_OF[r.kind],
                own_port=port_code(ports[s.rule][s.side]), partner_port=port_code(ports[s.rule][1 - s.side]),
                weight=r.weight, reversal=r.reverse_of is not None, final=r.irreversible))
        first.append(len(entries))
    free = FREE_CODE
    return FirmwareTables(rs.target.name, tables.labels, free, _palette(tables.n_labels, free), tuple(first),
                          tuple(entries), len(rs.rules), max((r.id for r in rs.rules), default=0),
                          source, layout is not None, _seed_box(rs, layout))


#: The largest rule id and state number the controller's messages carry (16-bit fields).
MESSAGE_LIMIT = 0xFFFF


def _check_widths(rs: RuleSet, n_labels: int, source: str | None) -> None:
    """GgcError ``firmware-too-large`` when a rule id or a state number does not fit in the
    controller's 16-bit message fields (a hand-edited rules.json may number its rules so)."""
    big = next((r for r in rs.rules if r.id > MESSAGE_LIMIT), None)
    if big is not None:
        raise GgcError(Diagnostic(
            f"rule id {big.id:,} is above {MESSAGE_LIMIT:,}, the largest the module controller's "
            "messages carry", FIRMWARE_TOO_LARGE, path=source,
            hint="renumber the rules 1, 2, …"))
    if n_labels - 1 > MESSAGE_LIMIT:
        raise GgcError(Diagnostic(
            f"the rule set has {n_labels:,} states, more than the {MESSAGE_LIMIT + 1:,} the module "
            "controller's messages carry", FIRMWARE_TOO_LARGE, path=source))


def _seed_box(rs: RuleSet, layout: Layout | None
              ) -> tuple[tuple[int, int, int, int], tuple[int, int, int, int]]:
    """:attr:`FirmwareTables.seed_box`: the reach of the layout's cells round each module of the
    seed rules (constructions between two free modules)."""
    boxes = [[0, 0, 0, 0], [0, 0, 0, 0]]
    if layout is None:
        return ((0, 0, 0, 0), (0, 0, 0, 0))
    at = {m.name: (m.x, m.y) for m in layout.modules}
    xs = [x for x, _ in at.values()]
    ys = [y for _, y in at.values()]
    for r in rs.rules:
        edge = r.provenance.edge
        if r.kind is not RuleKind.CONSTRUCT or r.lhs != (rs.free_label, rs.free_label) or edge is None:
            continue
        for side, node in enumerate(edge):
            if node in at:
                x, y = at[node]
                reach = (x - min(xs), max(xs) - x, y - min(ys), max(ys) - y)
                boxes[side] = [max(b, 1000 * c + 500) for b, c in zip(boxes[side], reach)]
    a, b = boxes
    return ((a[0], a[1], a[2], a[3]), (b[0], b[1], b[2], b[3]))


# ---------------------------------------------------------------------------------------------
# C

def _c_names(labels: Sequence[str]) -> list[str]:
    out: list[str] = []
    used: set[str] = set()
    for lab in labels:
        base = "GGC_S_" + re.sub(r"[^A-Za-z0-9]", "_", lab)
        name, k = base, 2
        while name in used:
            name = f"{base}_{k}"
            k += 1
        used.add(name)
        out.append(name)
    return out


def _c_string(text: str) -> str:
    return '"' + "".join(c if c.isascii() and c.isprintable() and c not in '"\\?' else f"\\{ord(c):03o}"
                         for c in text) + '"'


def _comment_text(text: str) -> str:
    return text.replace("*/", "* /").replace("\n", " ")


def _banner(t: FirmwareTables, what: str) -> str:
    src = _comment_text(t.source or "(unknown)")
    return "\n".join(comment([
        f"{what} — firmware tables for target '{_comment_text(t.target)}'.",
        f"Generated by {generator()} from {src}; do not edit.",
        f"{len(t.labels)} states, {t.n_rules} rules, {len(t.entries)} table entries, "
        f"{t.table_bytes} bytes of tables.",
        "Protocol: docs/firmware.md."], "/*")) + "\n"


def _header_file(t: FirmwareTables) -> str:
    """``ggc_rules.h``."""
    st, _ = t.ctype("state")
    rl, _ = t.ctype("rule")
    ix, _ = t.ctype("index")
    wt, _ = t.ctype("weight")
    names = _c_names(t.labels)
    enum = ",\n".join(f"    {n} = {i}" for i, n in enumerate(names))
    return _banner(t, "ggc_rules.h") + f"""#ifndef GGC_RULES_H
#define GGC_RULES_H

#include <stdint.h>

#define GGC_GENERATOR_VERSION "{__version__}"
#define GGC_TARGET_NAME {_c_string(t.target)}
#define GGC_NUM_STATES {len(t.labels)}u
#define GGC_NUM_RULES {t.n_rules}u
#define GGC_NUM_ENTRIES {len(t.entries)}u
#define GGC_TABLE_BYTES {t.table_bytes}u
#define GGC_FREE_STATE {t.free}u

/* The room a seed claims: how far the target's cells reach west, east, south and north of the
 * centre of a seed module playing side 0 (SEED0) or side 1 (SEED1) of the seed rule, in 1/1000
 * of a module's side (0: no layout). */
#define GGC_SEED0_WEST {t.seed_box[0][0]}u
#define GGC_SEED0_EAST {t.seed_box[0][1]}u
#define GGC_SEED0_SOUTH {t.seed_box[0][2]}u
#define GGC_SEED0_NORTH {t.seed_box[0][3]}u
#define GGC_SEED1_WEST {t.seed_box[1][0]}u
#define GGC_SEED1_EAST {t.seed_box[1][1]}u
#define GGC_SEED1_SOUTH {t.seed_box[1][2]}u
#define GGC_SEED1_NORTH {t.seed_box[1][3]}u

/* Ports, clockwise: N E S W (a module's own frame); GGC_PORT_NONE: not fixed by the target. */
#define GGC_PORT_N 0u
#define GGC_PORT_E 1u
#define GGC_PORT_S 2u
#define GGC_PORT_W 3u
#define GGC_PORT_NONE {PORT_NONE}u

/* What the two modules do to their link when the rule fires. */
#define GGC_ACTION_NONE 0u
#define GGC_ACTION_CONNECT 1u
#define GGC_ACTION_DISCONNECT 2u

typedef {st} ggc_state_t;
typedef {rl} ggc_rule_t;
typedef {ix} ggc_index_t;
typedef {wt} ggc_weight_t;

/* The states (labels) of the rule set; GGC_S_A is the free state. */
enum ggc_state_code {{
{enum}
}};

/* One table entry, unpacked: what a module in state `own` may do under rule `rule`. */
typedef struct {{
    ggc_state_t own;          /* this module's state (the entry is listed under it) */
    ggc_rule_t rule;          /* the rule number: sent in the handshake */
    uint8_t role;             /* which side of the rule this module is: 0 or 1 */
    ggc_state_t partner;      /* the state the partner must be in */
    uint8_t connected;        /* 1: the partner is a docked neighbour; 0: a module of another structure */
    ggc_state_t new_own;      /* this module's state afterwards */
    ggc_state_t new_partner;  /* the partner's state afterwards */
    uint8_t action;           /* GGC_ACTION_* */
    uint8_t own_port;         /* the port this module docks/undocks at (GGC_PORT_NONE: any) */
    uint8_t partner_port;     /* the partner's port */
    uint8_t reversal;         /* 1: this rule undoes a forward rule */
    uint8_t final;            /* 1: the irreversible rule that completes the target */
    ggc_weight_t weight;
}} ggc_entry_t;

/* Entries of state s are the indices ggc_first_entry(s) .. ggc_end_entry(s) - 1. */
unsigned ggc_first_entry(ggc_state_t s);
unsigned ggc_end_entry(ggc_state_t s);
ggc_entry_t ggc_entry(unsigned e);

/* Choose one candidate of state `own` with probability proportional to weight, from a uniform
 * u in [0, 1) (with reversals_only: among the reversal rules, for ASA decomposition).
 * Returns the entry index, or -1 when the state has no candidate. */
int ggc_choose(ggc_state_t own, double u, int reversals_only);

/* Whether a module in state `partner_state` is the partner entry e needs. */
int ggc_partner_fits(unsigned e, ggc_state_t partner_state);

/* The partner's side of the handshake: the entry of rule `rule` for a module in state `own`
 * whose initiator plays `initiator_role` and is in `initiator_state`; -1 if it does not apply. */
int ggc_accept(ggc_state_t own, unsigned rule, unsigned initiator_role, ggc_state_t initiator_state);

/* Apply entry e: *own and *partner get their new states (a module sets only its own; the
 * partner does the same with its accepted entry). Returns the entry's action. */
unsigned ggc_apply(unsigned e, ggc_state_t *own, ggc_state_t *partner);

/* The LED colour of a state as 0xRRGGBB, and the state a colour shows (-1: none). */
uint32_t ggc_led_rgb(ggc_state_t s);
int ggc_state_of_rgb(uint32_t rgb);

/* Docking pose: a module facing `own_orientation` (the world direction of its own N port,
 * 0..3 = N E S W) wants a partner docked at its port `own_port` through the partner's port
 * `partner_port`. Gives the partner's cell relative to this one (x east, y north) and the
 * orientation the partner must take. Returns 0, or -1 when a port is GGC_PORT_NONE. */
int ggc_dock_pose(unsigned own_orientation, unsigned own_port, unsigned partner_port,
                  int *dx, int *dy, unsigned *partner_orientation);

/* Bytes of all tables (equals GGC_TABLE_BYTES). */
unsigned long ggc_table_bytes(void);

#ifdef GGC_STATE_NAMES
/* The rule set's name of a state (costs the strings' bytes; off by default). */
const char *ggc_state_name(ggc_state_t s);
#endif

#endif /* GGC_RULES_H */
"""


def _c_array(ctype: str, name: str, values: Sequence[Any], per_line: int = 16) -> str:
    items = [str(v) for v in values] or ["0"]
    lines = []
    for i in range(0, len(items), per_line):
        lines.append("    " + ", ".join(items[i:i + per_line]))
    return f"static const {ctype} {name}[{max(len(values), 1)}] = {{\n" + ",\n".join(lines) + "\n};\n"


def _c_weight(w: float | int, ctype: str) -> str:
    if ctype == "double":
        return repr(float(w))
    return f"{int(w)}u"


def _source_file(t: FirmwareTables) -> str:
    """``ggc_rules.c``: the tables and the reference runtime."""
    st, _ = t.ctype("state")
    rl, _ = t.ctype("rule")
    ix, _ = t.ctype("index")
    wt, _ = t.ctype("weight")
    E = t.entries
    led = ",\n".join(f"    {{{r}, {g}, {b}}}" for r, g, b in t.led)
    names = ",\n".join(f"    {_c_string(lab)}" for lab in t.labels)
    parts = [
        _banner(t, "ggc_rules.c"),
        '#include "ggc_rules.h"\n\n',
        "/* Entry e belongs to state s when ggc_first_[s] <= e < ggc_first_[s + 1]. */\n",
        _c_array(ix, "ggc_first_", t.first),
        "\n/* LED colour of each state: R, G, B. */\n",
        f"static const uint8_t ggc_led_[{len(t.labels)}][3] = {{\n{led}\n}};\n\n",
        _c_array(rl, "ggc_entry_rule_", [e.rule for e in E]),
        _c_array(st, "ggc_entry_partner_", [e.partner for e in E]),
        _c_array(st, "ggc_entry_new_own_", [e.new_own for e in E]),
        _c_array(st, "ggc_entry_new_partner_", [e.new_partner for e in E]),
        "/* bit 0 role, bit 1 connected, bits 2-3 action, bit 4 reversal, bit 5 final */\n",
        _c_array("uint8_t", "ggc_entry_flags_", [f"0x{e.flags:02x}u" for e in E], 12),
        "/* own port in the low nibble, partner port in the high nibble (15: none) */\n",
        _c_array("uint8_t", "ggc_entry_ports_", [f"0x{e.ports:02x}u" for e in E], 12),
        _c_array(wt, "ggc_entry_weight_", [_c_weight(e.weight, wt) for e in E], 12),
        "\n#ifdef GGC_STATE_NAMES\n",
        f"static const char *const ggc_state_names_[{len(t.labels)}] = {{\n{names}\n}};\n\n",
        "const char *ggc_state_name(ggc_state_t s)\n{\n"
        "    return s < GGC_NUM_STATES ? ggc_state_names_[s] : \"?\";\n}\n#endif\n",
        _RUNTIME,
    ]
    return "".join(parts)


_RUNTIME = r"""
unsigned long ggc_table_bytes(void)
{
    return (unsigned long)(sizeof ggc_first_ + sizeof ggc_led_ + sizeof ggc_entry_rule_
        + sizeof ggc_entry_partner_ + sizeof ggc_entry_new_own_ + sizeof ggc_entry_new_partner_
        + sizeof ggc_entry_flags_ + sizeof ggc_entry_ports_ + sizeof ggc_entry_weight_);
}

unsigned ggc_first_entry(ggc_state_t s)
{
    return s < GGC_NUM_STATES ? (unsigned)ggc_first_[s] : 0u;
}

unsigned ggc_end_entry(ggc_state_t s)
{
    return s < GGC_NUM_STATES ? (unsigned)ggc_first_[s + 1u] : 0u;
}

ggc_entry_t ggc_entry(unsigned e)
{
    ggc_entry_t x;
    unsigned s = 0;
    uint8_t f = ggc_entry_flags_[e];
    while (ggc_first_[s + 1u] <= e) {
        s++;
    }
    x.own = (ggc_state_t)s;
    x.rule = ggc_entry_rule_[e];
    x.role = (uint8_t)(f & 0x01u);
    x.partner = ggc_entry_partner_[e];
    x.connected = (uint8_t)((f >> 1) & 0x01u);
    x.new_own = ggc_entry_new_own_[e];
    x.new_partner = ggc_entry_new_partner_[e];
    x.action = (uint8_t)((f >> 2) & 0x03u);
    x.own_port = (uint8_t)(ggc_entry_ports_[e] & 0x0Fu);
    x.partner_port = (uint8_t)(ggc_entry_ports_[e] >> 4);
    x.reversal = (uint8_t)((f >> 4) & 0x01u);
    x.final = (uint8_t)((f >> 5) & 0x01u);
    x.weight = ggc_entry_weight_[e];
    return x;
}

/* The same floating-point operations, in the same order, as the thesis scheduler of
 * ggc/sim (cumulative weights summed left to right, then the first entry whose cumulative
 * weight exceeds u * total, the last one if rounding leaves none): a module choosing with u
 * picks what the model picks with u. */
int ggc_choose(ggc_state_t own, double u, int reversals_only)
{
    unsigned b, e, i, last = 0u;
    double total = 0.0, acc = 0.0, x;
    int found = 0;
    if (own >= GGC_NUM_STATES) {
        return -1;
    }
    b = ggc_first_[own];
    e = ggc_first_[own + 1u];
    for (i = b; i < e; i++) {
        if (!reversals_only || (ggc_entry_flags_[i] & 0x10u)) {
            total += (double)ggc_entry_weight_[i];
            last = i;
            found = 1;
        }
    }
    if (!found) {
        return -1;
    }
    x = u * total;
    for (i = b; i < last; i++) {
        if (reversals_only && !(ggc_entry_flags_[i] & 0x10u)) {
            continue;
        }
        acc += (double)ggc_entry_weight_[i];
        if (x < acc) {
            return (int)i;
        }
    }
    return (int)last;
}

int ggc_partner_fits(unsigned e, ggc_state_t partner_state)
{
    return e < GGC_NUM_ENTRIES && ggc_entry_partner_[e] == partner_state;
}

int ggc_accept(ggc_state_t own, unsigned rule, unsigned initiator_role, ggc_state_t initiator_state)
{
    unsigned i;
    if (own >= GGC_NUM_STATES) {
        return -1;
    }
    for (i = ggc_first_[own]; i < ggc_first_[own + 1u]; i++) {
        if (ggc_entry_rule_[i] == rule && (ggc_entry_flags_[i] & 0x01u) != (initiator_role & 0x01u)
            && ggc_entry_partner_[i] == initiator_state) {
            return (int)i;
        }
    }
    return -1;
}

unsigned ggc_apply(unsigned e, ggc_state_t *own, ggc_state_t *partner)
{
    if (own) {
        *own = ggc_entry_new_own_[e];
    }
    if (partner) {
        *partner = ggc_entry_new_partner_[e];
    }
    return (unsigned)((ggc_entry_flags_[e] >> 2) & 0x03u);
}

uint32_t ggc_led_rgb(ggc_state_t s)
{
    if (s >= GGC_NUM_STATES) {
        return 0u;
    }
    return ((uint32_t)ggc_led_[s][0] << 16) | ((uint32_t)ggc_led_[s][1] << 8) | (uint32_t)ggc_led_[s][2];
}

int ggc_state_of_rgb(uint32_t rgb)
{
    unsigned s;
    for (s = 0; s < GGC_NUM_STATES; s++) {
        if (ggc_led_rgb((ggc_state_t)s) == rgb) {
            return (int)s;
        }
    }
    return -1;
}

int ggc_dock_pose(unsigned own_orientation, unsigned own_port, unsigned partner_port,
                  int *dx, int *dy, unsigned *partner_orientation)
{
    static const int step_x[4] = {0, 1, 0, -1};
    static const int step_y[4] = {1, 0, -1, 0};
    unsigned world;
    if (own_port > 3u || partner_port > 3u || own_orientation > 3u) {
        return -1;
    }
    world = (own_port + own_orientation) & 3u;
    *dx = step_x[world];
    *dy = step_y[world];
    /* The partner's port must face back: partner_port + orientation == world + 2 (mod 4). */
    *partner_orientation = (world + 2u + 4u - partner_port) & 3u;
    return 0;
}
"""


# ---------------------------------------------------------------------------------------------
# JSON and the size report

def _json_file(t: FirmwareTables) -> str:
    """``firmware.json`` (format ggc-firmware/1): the same tables for platforms that are not C."""
    def dump(x: Any) -> str:
        return json.dumps(x, ensure_ascii=False, separators=(", ", ": "))

    def port(p: int) -> str | None:
        return PORTS[p] if p != PORT_NONE else None

    def num(w: float | int) -> float | int:
        return int(w) if float(w).is_integer() else float(w)

    lines = ["{",
             *header_lines(header(FORMAT, source=t.source, null_source=True)),
             f'  "target": {dump(t.target)},',
             f'  "ports": {dump(list(PORTS))},',
             f'  "actions": {dump(list(ACTIONS))},',
             f'  "ports_from_layout": {dump(t.laid_out)},',
             f'  "free_state": {t.free},',
             f'  "table_bytes": {t.table_bytes},',
             '  "states": [']
    states = []
    for i, lab in enumerate(t.labels):
        r, g, b = t.led[i]
        states.append("    " + dump({"code": i, "label": lab, "led": f"#{r:02x}{g:02x}{b:02x}",
                                     "first": t.first[i], "count": t.first[i + 1] - t.first[i]}))
    lines.append(",\n".join(states))
    lines.append("  ],")
    lines.append('  "entries": [')
    rows = []
    for e in t.entries:
        rows.append("    " + dump({
            "own": e.own, "rule": e.rule, "role": e.role, "partner": e.partner,
            "connected": e.connected, "new_own": e.new_own, "new_partner": e.new_partner,
            "action": ACTIONS[e.action], "own_port": port(e.own_port),
            "partner_port": port(e.partner_port), "weight": num(e.weight),
            "reversal": e.reversal, "final": e.final}))
    lines.append(",\n".join(rows))
    lines.append("  ]")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _size_report(t: FirmwareTables) -> str:
    """Bytes per module, table by table (every module carries all tables)."""
    sizes = t.sizes()
    out = [f"{generator()} firmware tables for target '{t.target}' (from {t.source or '?'})",
           f"{len(t.labels)} states, {t.n_rules} rules, {len(t.entries)} entries; column types: "
           + ", ".join(f"{k} {t.ctype(k)[0]}" for k in ("state", "rule", "index", "weight")),
           ""]
    width = max(len(k) for k in sizes)
    for k, v in sizes.items():
        out.append(f"  {k:<{width}}  {v:6d} bytes")
    out.append(f"  {'total':<{width}}  {t.table_bytes:6d} bytes per module "
               f"({t.table_bytes / 1024:.2f} KiB; the runtime's code is extra)")
    return "\n".join(out) + "\n"


def convert(tables: FirmwareTables) -> dict[str, str]:
    """The files of ``tables`` by name: ``ggc_rules.h``, ``ggc_rules.c``, ``firmware.json``,
    ``size.txt`` and the module controller (``ggc_hal.h``, ``ggc_controller.h``,
    ``ggc_controller.c``: the same for every rule set, built against its ``ggc_rules.h``)."""
    files = {"ggc_rules.h": _header_file(tables), "ggc_rules.c": _source_file(tables),
             "firmware.json": _json_file(tables), "size.txt": _size_report(tables)}
    for name, text in CONTROLLER_SOURCES.items():
        files[name] = _controller_banner(name) + text
    return files


def _controller_banner(name: str) -> str:
    return "\n".join(comment([f"{name} — the ggc module controller.",
                              f"Generated by {generator()}; do not edit.",
                              "HAL and protocol: docs/firmware.md."], "/*")) + "\n"


# ---------------------------------------------------------------------------------------------
# The reference stepper

@dataclass(frozen=True, slots=True)
class Event:
    """A successful attempt: attempt number (1-based), rule, the modules playing side 0 and 1."""

    t: int
    rule: int
    x: int
    y: int


def _choose(t: FirmwareTables, own: int, u: float) -> int:
    """:c:func:`ggc_choose` without the reversal mask, operation for operation."""
    b, e = t.first[own], t.first[own + 1]
    if b == e:
        return -1
    total = 0.0
    for i in range(b, e):
        total += float(t.entries[i].weight)
    x = u * total
    acc = 0.0
    for i in range(b, e - 1):
        acc += float(t.entries[i].weight)
        if x < acc:
            return i
    return e - 1


def well_mixed_trajectory(t: FirmwareTables, n: int, uniforms: Iterator[float], attempts: int
                          ) -> tuple[list[Event], list[int], list[list[int]]]:
    """Run ``attempts`` attempts of the thesis scheduler (docs/semantics.md §4) over the firmware
    tables with ``n`` modules, drawing from ``uniforms`` (floats in [0, 1)).

    Draws, in order, per attempt: the module ``m = int(u·n)``; if its state has candidates, the
    rule (:func:`_choose`); for a rule between connected modules, if m has neighbours, one of
    them ``int(u·deg)`` (its neighbour list in docking order, a removed link replaced by the
    last); for a construction, another module ``k = int(u·(n-1))``, skipping m. The pair applies
    when the partner's state fits and, for a construction, it lies in another structure.

    Returns the events, the final states and the final neighbour lists.
    """
    label = [t.free] * n
    adj: list[list[int]] = [[] for _ in range(n)]
    comp = list(range(n))
    events: list[Event] = []

    def relabel_component(start: int, cid: int) -> None:
        stack = [start]
        comp[start] = cid
        while stack:
            v = stack.pop()
            for w in adj[v]:
                if comp[w] != cid:
                    comp[w] = cid
                    stack.append(w)

    fresh = n
    for step in range(1, attempts + 1):
        m = int(next(uniforms) * float(n))
        e = _choose(t, label[m], next(uniforms)) if t.first[label[m]] != t.first[label[m] + 1] else -1
        if e < 0:
            continue
        ent = t.entries[e]
        if ent.connected:
            d = len(adj[m])
            if d == 0:
                continue
            o = adj[m][int(next(uniforms) * float(d))]
            if label[o] != ent.partner:
                continue
        else:
            k = int(next(uniforms) * float(n - 1))
            o = k + 1 if k >= m else k
            if label[o] != ent.partner or comp[o] == comp[m]:
                continue
        label[m], label[o] = ent.new_own, ent.new_partner
        if ent.action == 1:
            adj[m].append(o)
            adj[o].append(m)
            relabel_component(o, comp[m])
        elif ent.action == 2:
            for a, b in ((m, o), (o, m)):
                j = adj[a].index(b)
                adj[a][j] = adj[a][-1]
                adj[a].pop()
            relabel_component(o, fresh)
            fresh += 1
        x, y = (m, o) if ent.role == 0 else (o, m)
        events.append(Event(step, ent.rule, x, y))
    return events, label, adj
