"""The reference controller's idle behaviour: free modules alternate wandering (W) and standing
still (X) for random durations, and a module that has slid out of a port wanders off. The
moves themselves are the world's motion layer (the HAL's drive primitives, ``_world.c``).
"""

from __future__ import annotations

import numpy as np

from ggc.sim.kinematic.hal import ARRIVED, STOP, WANDER, Hal
from ggc.sim.kinematic.params import KinematicParams
from ggc.sim.kinematic.state import LEAVE, Modules, W, X

__all__ = ["Behaviour"]


class Behaviour:
    """The W/X timers of one world's free modules."""

    def __init__(self, modules: Modules, params: KinematicParams, rng: np.random.Generator, hal: Hal) -> None:
        self.m = modules
        self.p = params
        self.rng = rng
        self.hal = hal

    def start_idle(self) -> None:
        """Every module starts wandering or stationary (even odds), with a random time left."""
        m, n = self.m, self.m.n
        wander = self.rng.random(n) < 0.5
        m.beh[:] = np.where(wander, W, X)
        m.timer[:] = np.where(wander, self.rng.uniform(*self.p.wander_time, n),
                              self.rng.uniform(*self.p.stationary_time, n))
        self.hal.drive_many(np.nonzero(wander)[0], WANDER)
        self.hal.drive_many(np.nonzero(~wander)[0], STOP)

    def timers(self, dt: float) -> None:
        """Free idle modules whose time in W or X has run out switch to the other (a module held
        for a seed stays)."""
        m = self.m
        m.timer -= dt
        free_idle = (m.sid < 0) & ((m.beh == W) | (m.beh == X)) & (m.held_by < 0)
        flip = free_idle & (m.timer <= 0)
        if flip.any():
            to_x = np.nonzero(flip & (m.beh == W))[0]
            to_w = np.nonzero(flip & (m.beh == X))[0]
            m.beh[to_x] = X
            m.beh[to_w] = W
            m.timer[to_x] = self.rng.uniform(*self.p.stationary_time, len(to_x))
            m.timer[to_w] = self.rng.uniform(*self.p.wander_time, len(to_w))
            self.hal.drive_many(to_x, STOP)
            self.hal.drive_many(to_w, WANDER)

    def arrivals(self) -> None:
        """A module out of its port (a disc again) wanders off."""
        m = self.m
        done = np.nonzero(((self.hal.flags & ARRIVED) != 0) & (m.beh == LEAVE))[0]
        if len(done):
            m.beh[done] = W
            m.timer[done] = self.rng.uniform(*self.p.wander_time, len(done))
            self.hal.drive_many(done, WANDER)
