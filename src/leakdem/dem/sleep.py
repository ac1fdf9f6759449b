"""When a resting body stops being integrated, and what wakes it.

A body is put to sleep by the integration kernel (``kernels._integrate``) once it has been
calm for ``dwell`` seconds: its speed and rim speed below ``velocity`` x sqrt(g d) and the
per-step change of its net force (contacts, gravity, seepage) and of its torque / radius
below ``force`` x its own weight. It then rests where it stands, and a contact between two
still bodies is neither recomputed nor changed. It wakes when its net force or torque has
moved beyond the force threshold from the value it fell asleep with (a neighbour that
moves, a seepage force that changes), when a contact forms or breaks at it, or when a wall
it touches moves. Both thresholds are fractions of the scene's own scales, so one setting
serves every particle size.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError


@dataclass(frozen=True)
class SleepPolicy:
    """Sleep thresholds. ``velocity``: fraction of sqrt(g d_mean) (-); ``force``: fraction
    of the body's weight m g (-); ``dwell``: calm time before sleeping (s). ``enabled``
    False integrates every body every step, bit for bit as without this policy."""

    enabled: bool = False
    velocity: float = 1e-3
    force: float = 0.05
    dwell: float = 0.01

    def __post_init__(self):
        for key, v in (("velocity", self.velocity), ("force", self.force), ("dwell", self.dwell)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ConfigError(f"dem.sleep_{key}", v, "a number > 0")

    def kernel_row(self, mean_diameter: float, gravity: float, dt: float) -> np.ndarray:
        """(speed threshold m/s, force threshold per unit mass m/s^2, dwell in steps);
        a dwell of 0 steps switches sleeping off in the kernel."""
        if not self.enabled:
            return np.zeros(3)
        g = gravity if gravity > 0.0 else 9.81
        return np.array([self.velocity * math.sqrt(g * mean_diameter), self.force * g,
                         float(max(1, math.ceil(self.dwell / dt)))])
