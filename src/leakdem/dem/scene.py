"""Observers that change a running scene: a wall schedule and a seeded pourer.

Both are plain callables for ``Simulation.run(observers=...)``; ``observer(sim)`` checks
them against the scene before any step is taken and returns the ``(interval, callable)``
pair ``run`` expects. Between two calls the kernel runs uninterrupted, so a schedule costs
nothing in the steps between its actions.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .geometry import closest_point
from .simulation import critical_timestep
from .model import Particles

ACTIONS = ("activate", "deactivate", "velocity")


def _check_every(key, every):
    if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
        raise ConfigError(key, every, "a whole number of steps >= 1")
    return int(every)


class WallSchedule:
    """Wall actions at prescribed times (s of ``sim.time``), applied as an observer.

    ``actions`` is a list of ``(time, action)`` with ``action`` one of
    ``("activate", wall)``, ``("deactivate", wall)`` or ``("velocity", wall, vx, vz)``.
    An action is applied at the first observer call at or after its time, i.e. within
    ``every`` steps; ``log`` records each as ``(time, step, action)`` where it was applied.
    ``WallSchedule.move(wall, (vx, vz), t0, t1)`` gives the two actions of a wall moving at
    a prescribed velocity over the window [t0, t1).
    """

    def __init__(self, actions, every: int = 50):
        self.every = _check_every("schedule.every", every)
        parsed = []
        for k, item in enumerate(actions):
            try:
                t, action = item
                t = float(t)
            except (TypeError, ValueError):
                raise ConfigError(f"schedule[{k}]", item, "a pair (time, action)") from None
            if not (math.isfinite(t) and t >= 0.0):
                raise ConfigError(f"schedule[{k}].time", t, "a time >= 0 s")
            action = tuple(action)
            if not action or action[0] not in ACTIONS:
                raise ConfigError(f"schedule[{k}].action", action, f"an action starting with one of {list(ACTIONS)}")
            n_args = 4 if action[0] == "velocity" else 2
            if len(action) != n_args:
                raise ConfigError(f"schedule[{k}].action", action,
                                  f"{action[0]!r} with {n_args - 1} argument(s) (wall{', vx, vz' if n_args == 4 else ''})")
            if action[0] == "velocity" and not all(math.isfinite(float(v)) for v in action[2:]):
                raise ConfigError(f"schedule[{k}].velocity", action[2:], "finite velocities (m/s)")
            parsed.append((t, action))
        self.actions = sorted(parsed, key=lambda a: a[0])  # stable: equal times keep their order
        self._next = 0
        self.log = []

    @staticmethod
    def move(wall, velocity, t0, t1):
        """The two actions of wall ``wall`` moving at ``velocity`` (m/s) from t0 to t1 (s)."""
        if not t1 > t0:
            raise ConfigError(f"schedule.move.{wall}", (t0, t1), "a window t0 < t1 (s)")
        return [(t0, ("velocity", wall, float(velocity[0]), float(velocity[1]))),
                (t1, ("velocity", wall, 0.0, 0.0))]

    def observer(self, sim):
        """Check every wall name against ``sim``; return ``(every, self)``."""
        for _, action in self.actions:
            sim.walls.index(action[1])  # raises naming the wall and the allowed ones
        return (self.every, self)

    @property
    def done(self) -> bool:
        return self._next >= len(self.actions)

    def __call__(self, sim) -> None:
        # Half a step of slack: sim.time is a sum of steps and may round below t.
        while self._next < len(self.actions) and self.actions[self._next][0] <= sim.time + 0.5 * sim.dt:
            t, action = self.actions[self._next]
            if action[0] == "velocity":
                sim.set_wall_velocity(action[1], action[2], action[3])
            else:
                sim.set_wall_active(action[1], action[0] == "activate")
            self.log.append((sim.time, sim.step, action))
            self._next += 1


class Pourer:
    """Insert disks at random non-overlapping positions in a region at a given rate.

    Parameters
    ----------
    region : (x0, x1, z0, z1)
        Where the disks' centres may go (m); a disk lies wholly inside it.
    rate : float
        Disks per second of simulated time.
    radius_range : (rmin, rmax)
        Radii uniform in [rmin, rmax] (m).
    density : float
        Solid density (kg/m3).
    seed : int
        Seed of the generator of radii and positions: the same seed, scene and settings
        insert the same disks.
    total : int, optional
        Disks to insert in all (default: no limit).
    velocity : (vx, vz)
        Initial velocity of every inserted disk (m/s).
    start : float, optional
        Time (s) from which the rate counts; default the time ``observer`` is called.
    every : int
        Steps between insertions (the observer interval).
    attempts : int
        Random positions tried per disk before it is deferred to the next call.

    ``inserted`` counts the disks placed so far, ``deferred`` the ones that found no room
    at their call (they are tried again at the next).
    """

    def __init__(self, region, rate, radius_range, density, seed, total=None, velocity=(0.0, 0.0),
                 start=None, every=100, attempts=40):
        try:
            x0, x1, z0, z1 = (float(v) for v in region)
        except (TypeError, ValueError):
            raise ConfigError("pourer.region", region, "four numbers (x0, x1, z0, z1) in m") from None
        try:
            rmin, rmax = (float(v) for v in radius_range)
        except (TypeError, ValueError):
            raise ConfigError("pourer.radius_range", radius_range, "two radii (rmin, rmax) in m") from None
        if not 0.0 < rmin <= rmax:
            raise ConfigError("pourer.radius_range", radius_range, "radii 0 < rmin <= rmax (m)")
        if not (x1 - x0 > 2.0 * rmax and z1 - z0 > 2.0 * rmax):
            raise ConfigError("pourer.region", region, f"a region wider and taller than a disk ({2 * rmax:.4g} m)")
        if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0.0):
            raise ConfigError("pourer.rate", rate, "a rate > 0 disks/s")
        if not (isinstance(density, (int, float)) and density > 0.0):
            raise ConfigError("pourer.density", density, "a density > 0 kg/m3")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise ConfigError("pourer.seed", seed, "an integer seed")
        if total is not None and (isinstance(total, bool) or not isinstance(total, (int, np.integer)) or total < 0):
            raise ConfigError("pourer.total", total, "a number of disks >= 0 (or None)")
        self.region = (x0, x1, z0, z1)
        self.rate = float(rate)
        self.radius_range = (rmin, rmax)
        self.density = float(density)
        self.seed = int(seed)
        self.total = None if total is None else int(total)
        self.velocity = (float(velocity[0]), float(velocity[1]))
        if start is not None and not (isinstance(start, (int, float)) and math.isfinite(start)):
            raise ConfigError("pourer.start", start, "a time in s (or None: from the observer's start)")
        self.start = None if start is None else float(start)
        self.every = _check_every("pourer.every", every)
        self.attempts = _check_every("pourer.attempts", attempts)
        self.rng = np.random.default_rng(self.seed)
        self.inserted = 0
        self.deferred = 0

    def settings(self) -> dict:
        """What reproduces the pour (for artefacts)."""
        return {"region": list(self.region), "rate": self.rate, "radius_range": list(self.radius_range),
                "density": self.density, "seed": self.seed, "total": self.total,
                "velocity": list(self.velocity), "start": self.start, "every": self.every,
                "attempts": self.attempts}

    def observer(self, sim):
        """Check the pour against ``sim`` (region in the domain, the smallest disk stable at
        sim.dt); return ``(every, self)``."""
        x0, x1, z0, z1 = self.region
        d = sim.domain
        if not (x0 > d[0] and x1 < d[1] and z0 > d[2] and z1 < d[3]):
            raise ConfigError("pourer.region", self.region, f"a region inside the domain {d.tolist()} m")
        rmin = self.radius_range[0]
        crit = critical_timestep(Particles.create([0.0], [0.0], [rmin], self.density), sim.model)
        if sim.dt > crit:
            raise ConfigError("pourer.radius_range", self.radius_range,
                              f"radii whose critical step ({crit:.4g} s at rmin) is at least the running dt {sim.dt:.4g} s")
        if self.start is None:
            self.start = float(sim.time)
        return (self.every, self)

    @property
    def done(self) -> bool:
        return self.total is not None and self.inserted >= self.total

    def __call__(self, sim) -> None:
        due = int(math.floor(self.rate * (sim.time - self.start))) if sim.time > self.start else 0
        if self.total is not None:
            due = min(due, self.total)
        n = due - self.inserted
        if n <= 0:
            return
        x, z, r = self._place(sim, n)
        self.deferred = n - x.shape[0]
        if x.shape[0]:
            sim.add_particles(x, z, r, self.density, vx=np.full(x.shape, self.velocity[0]),
                              vz=np.full(x.shape, self.velocity[1]))
            self.inserted += x.shape[0]

    def _place(self, sim, n):
        x0, x1, z0, z1 = self.region
        rmin, rmax = self.radius_range
        p = sim.p
        # Disks already near the region: the only ones a new disk can touch.
        reach = 2.0 * max(rmax, sim.rmax)
        near = p.alive & (p.x > x0 - reach) & (p.x < x1 + reach) & (p.z > z0 - reach) & (p.z < z1 + reach)
        ox, oz, orr = list(p.x[near]), list(p.z[near]), list(p.r[near])
        walls = [(int(k), g) for k, g in zip(sim.wkind, sim.wgeom)]
        out_x, out_z, out_r = [], [], []
        for _ in range(n):
            r = self.rng.uniform(rmin, rmax)
            for _ in range(self.attempts):
                cx = self.rng.uniform(x0 + r, x1 - r)
                cz = self.rng.uniform(z0 + r, z1 - r)
                if ox:
                    d2 = (np.asarray(ox) - cx) ** 2 + (np.asarray(oz) - cz) ** 2
                    if np.any(d2 < (np.asarray(orr) + r) ** 2):
                        continue
                if any((cx - wx) ** 2 + (cz - wz) ** 2 < r * r
                       for wx, wz in (closest_point(k, g, cx, cz) for k, g in walls)):
                    continue
                out_x.append(cx)
                out_z.append(cz)
                out_r.append(r)
                ox.append(cx)
                oz.append(cz)
                orr.append(r)
                break
            else:
                break  # no room now: the rest waits for the next call
        return np.array(out_x), np.array(out_z), np.array(out_r)
