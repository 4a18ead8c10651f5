"""The world's side of the hardware-abstraction interface (HAL), in batch form: what every module
senses at the start of a step and what it commands, one array per quantity indexed by module,
so that a controller decides for all modules in one call per step (docs/kinematic.md, "The
HAL").

Inputs, written by the world before the controller runs:

* pose ``x``, ``y``, ``th`` (the thesis's robots have GPS and a compass); ``alive``;
* ``flags``: :data:`ARRIVED` (the drive primitive has reached its goal), :data:`BUMPED` (the
  last move was blocked), :data:`LATCH_FAILED`;
* ``ports``: bit ``d`` when port ``d`` (world direction N E S W) touches another module's face,
  bit ``4 + d`` when it is latched;
* the camera (modules with ``cam_on``): ``cam_n`` sightings, nearest first, each an LED state
  ``cam_led``, a range ``cam_range`` from the front face and a bearing ``cam_bearing`` relative
  to the heading (counter-clockwise positive); ``cam_who`` names the module seen (a simulator's
  convenience, not part of a robot's HAL);
* the messages delivered this step (:meth:`Hal.inbox`): sender, the port they came in by (or
  :data:`RADIO`), 16 bytes of payload;
* the clock (``time``) and a random source per module (``rng``, xoshiro256** states).

Outputs, written by the controller: the LED (``led``), the camera switch (``cam_on``), a drive
command (:meth:`Hal.drive`: one of the motion primitives below, executed by the world's motion
layer until it completes or another command replaces it), latch commands (:meth:`Hal.latch`,
:meth:`Hal.unlatch`), messages (:meth:`Hal.send`), and what a module applied this step
(``applied_rule``, ``applied_role``, ``applied_port``: the telemetry behind the invariant that
no rule is applied on one side only).

Motion primitives: :data:`STAY` (stand still as it is), :data:`STOP` (stand still, a disc again
once clear), :data:`HOLD` (square up facing north, stand still), :data:`WANDER` (drive at
``speed`` with a heading random walk, a random turn after a bump), :data:`GOTO` (drive to the
point (x, y) along a path planned round every structure near the way, then turn to heading th
and square up: :data:`ARRIVED`), :data:`STRAIGHT` (slide, square, to (x, y): :data:`ARRIVED`),
:data:`LEAVE` (slide out along world direction ``arg`` until a turning disc is clear:
:data:`ARRIVED`).
"""

from __future__ import annotations

import struct
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ggc.sim.kernel.rng import seed_rng

if TYPE_CHECKING:
    from ggc.sim.kinematic.native import WorldKernel

__all__ = ["STAY", "STOP", "HOLD", "WANDER", "GOTO", "STRAIGHT", "LEAVE", "ARRIVED", "BUMPED",
           "LATCH_FAILED", "LATCH", "UNLATCH", "RADIO", "BROADCAST", "CAMERA_MAX", "MSG",
           "APPROACH_TOL", "REPLAN_BLOCKED", "LEAVE_MIN", "LEAVE_STUCK", "Hal", "contact", "latched"]

STAY, STOP, HOLD, WANDER, GOTO, STRAIGHT, LEAVE = range(7)
ARRIVED, BUMPED, LATCH_FAILED = 1, 2, 4
LATCH, UNLATCH = 1, 2
#: The port number of the radio, and the addressee of a radio broadcast.
RADIO = 4
BROADCAST = -1
#: Sightings a camera reports per step at most.
CAMERA_MAX = 8

#: A message: sender, addressee (-1: radio broadcast), port (0-3 a port in world directions
#: N E S W, 4 the radio; on arrival the receiver's port), the step it is due, 16 bytes of data.
MSG = np.dtype([("src", "<i4"), ("dst", "<i4"), ("port", "<i4"), ("due", "<i4"), ("data", "u1", (16,))])

#: How close to its goal a GOTO turns to its final heading (units).
APPROACH_TOL = 0.2
#: Steps a GOTO may be blocked before it plans its path again.
REPLAN_BLOCKED = 15
#: A LEAVE slides at least this far (units), and turns another way after this long blocked (s).
LEAVE_MIN = 0.25
LEAVE_STUCK = 2.0


def contact(ports: npt.NDArray[np.uint8], d: int) -> npt.NDArray[np.bool_]:
    """Whether port ``d`` of each module touches another module's face."""
    return (ports & (1 << d)) != 0


def latched(ports: npt.NDArray[np.uint8], d: int) -> npt.NDArray[np.bool_]:
    """Whether port ``d`` of each module is latched."""
    return (ports & (16 << d)) != 0


class Hal:
    """One world's HAL arrays (views of its kernel's), with the clock and the per-module random
    sources. ``time`` is the time at the end of the step being decided."""

    def __init__(self, kernel: WorldKernel, seed: int) -> None:
        k = kernel
        self.kernel = k
        self.n = k.n
        self.time = 0.0
        self.x, self.y, self.th = k.x, k.y, k.th
        self.alive, self.flags, self.ports = k.alive, k.flags, k.ports
        self.cam_on, self.cam_n, self.cam_who = k.cam_on, k.cam_n, k.cam_who
        self.cam_led, self.cam_range, self.cam_bearing = k.cam_led, k.cam_range, k.cam_bearing
        self.led = k.led
        self.box, self.link = k.box, k.link
        self._seed = seed
        self._rng: npt.NDArray[np.uint64] | None = None
        self.applied_rule = np.full(k.n, -1, dtype=np.int32)
        self.applied_role = np.zeros(k.n, dtype=np.int8)
        self.applied_port = np.zeros(k.n, dtype=np.int8)

    @property
    def rng(self) -> npt.NDArray[np.uint64]:
        """Each module's own random source, ``(n, 4)`` xoshiro256** states seeded from (trial
        seed, module); made on first use."""
        if self._rng is None:
            self._rng = np.array([seed_rng((self._seed << 20) ^ (i + 1)) for i in range(self.n)],
                                 dtype=np.uint64).reshape(-1, 4)
        return self._rng

    # -- outputs --------------------------------------------------------------------------
    def drive(self, i: int, mode: int, x: float = 0.0, y: float = 0.0, th: float = 0.0, arg: int = 0) -> None:
        """Give module i a new drive command (it replaces the one running)."""
        k = self.kernel
        k.cmd_new[i] = 1
        k.cmd_mode[i] = mode
        k.cmd_x[i], k.cmd_y[i], k.cmd_th[i], k.cmd_arg[i] = x, y, th, arg

    def drive_many(self, idx: npt.NDArray[np.int64], mode: int) -> None:
        """The same argument-free drive command (STAY, STOP, HOLD, WANDER) for modules ``idx``."""
        k = self.kernel
        k.cmd_new[idx] = 1
        k.cmd_mode[idx] = mode

    def latch(self, i: int, port: int) -> None:
        """Latch module i's port to the face touching it (LATCH_FAILED if there is none)."""
        self.kernel.cmd_latch[i, port] = LATCH

    def unlatch(self, i: int, port: int) -> None:
        """Release the latch at module i's port (both sides)."""
        self.kernel.cmd_latch[i, port] = UNLATCH

    def send(self, i: int, port: int, data: bytes, dst: int = BROADCAST) -> None:
        """Send a message from module i: on a port (to the module touching it there) or by
        radio (``port`` RADIO; to module ``dst``, or to every module in range)."""
        self.kernel.post(i, port, dst, data)

    def applied(self, i: int, rule: int, role: int, port: int) -> None:
        """Report that module i applied its side ``role`` of rule ``rule`` (an index into the
        rule set) with the partner at ``port`` (RADIO: not at a port)."""
        self.applied_rule[i] = rule
        self.applied_role[i] = role
        self.applied_port[i] = port

    # -- inputs ---------------------------------------------------------------------------
    def inbox(self) -> npt.NDArray[Any]:
        """This step's messages (grouped by addressee)."""
        return self.kernel.inbox()

    @staticmethod
    def pack(fmt: str, *values: Any) -> bytes:
        """A payload (at most 16 bytes) in :mod:`struct` format ``fmt``."""
        data = struct.pack(fmt, *values)
        if len(data) > 16:
            raise ValueError(f"a message holds 16 bytes, not {len(data)}")
        return data
