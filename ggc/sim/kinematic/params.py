"""Physical parameters of the kinematic engine, with their defaults (docs/kinematic.md).

Lengths are in module side lengths (a module is a unit square; read "m" for a one-metre
module), times in seconds, angles in radians.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

__all__ = ["KinematicParams", "DEFAULT_MAX_SECONDS", "DOCK_ROOM", "PLAYER_STAGE", "FIRMWARE_ENGINES",
           "REFERENCE_ONLY", "FIRMWARE_ONLY"]

#: The engines whose modules run the compiled module controller (the firmware world); the other
#: kinematic engines take their decisions in Python.
FIRMWARE_ENGINES = ("kinematic",)
#: The KinematicParams fields of the Python world only: the firmware world's protocol has no
#: counterpart for them (the controller always relays a request to the growth point; structures
#: detach and decompose at the controller's own pace; the layout is ``ggc firmware``'s).
REFERENCE_ONLY = ("relay", "detach_rate", "decompose_rate", "embedding")
#: The KinematicParams fields of the radio between the modules' controllers, which the
#: firmware world added after results files first recorded KinematicParams: a results file of
#: another engine leaves them out (they did not shape its run).
RADIO = ("loss", "latency", "radio_range")
#: The KinematicParams fields of the firmware world only: the radio (the Python world's
#: decisions send no messages that could be lost or delayed) and the native camera's occlusion.
FIRMWARE_ONLY = ("occlusion", *RADIO)

#: Room a structure's outermost cell needs beyond its edge for a module to dock there: the
#: approach point lies 1.25 beyond the docking cell's centre (APPROACH_OFFSET in world.py) and
#: a turning module there is a disc of radius sqrt(2)/2 (units; plus 0.01).
DOCK_ROOM = 1.25 + math.sqrt(2.0) / 2 - 0.5 + 0.01

#: Default time limit of a trial (seconds of simulated time).
DEFAULT_MAX_SECONDS = 3600.0


@dataclass(frozen=True, slots=True)
class KinematicParams:
    """Everything physical about a kinematic trial besides the rule set, N and the seed."""

    #: Time step (s).
    dt: float = 0.1
    #: Forward speed of a driving module (units/s).
    speed: float = 1.0
    #: Largest turn rate of the differential drive when steering to a docking pose (rad/s).
    turn_rate: float = 1.5
    #: Heading random walk of a wandering module: standard deviation per square-root second.
    turn_noise: float = 0.6
    #: Camera range, from the module's front face to the seen module's centre (units).
    sensor_range: float = 1.2
    #: Camera field of view (rad), centred on the heading.
    fov: float = math.pi / 3
    #: (choice) The camera does not see a module hidden behind another: one whose sight line
    #: from the camera passes within 0.5 (a module's inscribed disc) of a nearer module's centre.
    #: The firmware world's native camera only (docs/kinematic.md, "The firmware world").
    occlusion: bool = False
    #: Free modules alternate wandering (W) and stationary (X) for durations drawn uniformly
    #: from these ranges (s).
    wander_time: tuple[float, float] = (5.0, 20.0)
    stationary_time: tuple[float, float] = (5.0, 20.0)
    #: Square arena side (units); None: ``max(min_arena, ceil(sqrt(N / density)))``.
    arena: float | None = None
    density: float = 0.08
    min_arena: float = 8.0
    #: Rate (1/s) per unit rule weight at which an enabled communication rule fires on a
    #: structure edge (messages along a docked connection are quick: a walk-back of three
    #: edges takes about a second).
    rule_rate: float = 0.5
    #: Rate (1/s) per unit rule weight at which an enabled destroy rule (a reversal that
    #: detaches a module) fires: slower than docking, so that structures grow, but fast
    #: enough to free the modules of a structure that cannot grow (docs/kinematic.md).
    detach_rate: float = 0.02
    #: Rate (1/s) at which a decomposing structure (ASA) pops its next reversal.
    decompose_rate: float = 0.5
    #: (choice) With ``seed_room``, a seed is started only where every cell of its target
    #: keeps ``seed_gap`` (default: the docking room, DOCK_ROOM) from every cell of the targets
    #: of the existing structures and of the seeds under way: structures never move, so two
    #: targets closer than that could not both be finished. The would-be seed asks over the
    #: broadcast channel with its position, as the thesis's robots do before docking.
    seed_room: bool = True
    seed_gap: float = DOCK_ROOM
    #: (choice) A wanderer that sees any module of a structure is told where the structure's
    #: growth point is (relayed over the docked connections). False: only a growth-point module
    #: itself, seen by the camera, answers — the thesis's Player/Stage procedure.
    relay: bool = True
    #: A docking attempt that has not reached its pose after this long is abandoned (s).
    approach_timeout: float = 60.0
    #: (firmware world) The probability that a radio message (a broadcast's copy to each
    #: receiver, or a unicast) is lost; messages on a docked port are never lost.
    loss: float = 0.0
    #: (firmware world) A radio message's delivery delay (s; rounded to whole steps of ``dt``).
    latency: float = 0.0
    #: (firmware world) How far a radio message reaches (units, centre to centre); None: the
    #: whole arena.
    radio_range: float | None = None
    #: Which grid embedding to build: "auto" (ggc.layout's z3 layout when it imports and
    #: solves the target, else backtracking) or "backtracking".
    embedding: str = "auto"

    def __post_init__(self) -> None:
        for name in ("dt", "speed", "turn_rate", "sensor_range", "fov", "density", "min_arena",
                     "approach_timeout"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"{name} must be a positive number, not {v}")
        for name in ("turn_noise", "rule_rate", "detach_rate", "decompose_rate", "seed_gap"):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise ValueError(f"{name} must be a number >= 0, not {v}")
        for name in ("wander_time", "stationary_time"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ValueError(f"{name} must be a range 0 < low <= high, not {(lo, hi)}")
        if not (0 <= self.loss <= 1):
            raise ValueError(f"loss must be a probability (from 0 to 1), not {self.loss}")
        if not (self.latency >= 0 and math.isfinite(self.latency / self.dt)):
            raise ValueError(f"latency must be a number >= 0 of at most {sys.float_info.max * self.dt:.3g} s "
                             f"(whole steps of dt {self.dt:g} s), not {self.latency}")
        if self.radio_range is not None and not (self.radio_range > 0 and math.isfinite(self.radio_range)):
            raise ValueError(f"radio_range must be a positive number, not {self.radio_range}")
        if self.arena is not None and not self.arena > 2:
            raise ValueError(f"arena must be larger than 2, not {self.arena}")
        if self.embedding not in ("auto", "backtracking"):
            raise ValueError(f"embedding is 'auto' or 'backtracking', not {self.embedding!r}")

    def arena_side(self, n_modules: int) -> float:
        if self.arena is not None:
            return float(self.arena)
        return float(max(self.min_arena, math.ceil(math.sqrt(n_modules / self.density))))


#: The thesis's Player/Stage protocol (Chapter 4), the ``kinematic-ps`` engine and the ``ps5.*``
#: experiments: a wanderer docks only with the growth-point module it sees itself, seeds start
#: wherever the target fits in the arena, and the rates are the ones this engine had before
#: relaying and seed room were added (communication 0.05/s, detaching 0.002/s per unit weight).
PLAYER_STAGE = KinematicParams(relay=False, seed_room=False, rule_rate=0.05, detach_rate=0.002)
