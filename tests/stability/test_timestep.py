"""The timestep guard with stiff contacts (E* x 100), at 1.1 x the critical estimate.

0.9 x (bounded) and 5 x (caught by the detector) are in tests/dem/test_engine.py. Here:
1.1 x is refused by the guard, and forced past it still stays bounded, because the PFC
estimate credits every body with at least four contacts of kn + ks (``critical_timestep``).
Measured on this pile: bounded up to 3.0 x over 10,000 steps, unstable from 3.25 x."""
import numpy as np
import pytest

from leakdem.dem import ContactModel, Particles, Simulation, Walls
from leakdem.dem.packing import lattice_fill
from leakdem.errors import ConfigError

STIFF = ContactModel(e_star=5e9)


def _pile():
    rng = np.random.default_rng(3)
    x, z, r = lattice_fill(0.0, 0.15, 0.0, 0.15, 0.006, 0.009, rng)
    p = Particles.create(x, z, r, 1800.0, vx=rng.normal(0, 0.05, x.size), vz=rng.normal(0, 0.05, x.size))
    w = Walls()
    w.add_segment("bottom", 0.0, 0.0, 0.15, 0.0)
    w.add_segment("left", 0.0, 0.0, 0.0, 0.35)
    w.add_segment("right", 0.15, 0.0, 0.15, 0.35)
    return p, w


def test_stiff_contacts_above_the_critical_estimate():
    p, w = _pile()
    probe = Simulation(p, w, STIFF, timestep_safety=0.9)
    crit = probe.dt_critical
    with pytest.raises(ConfigError, match="critical estimate"):
        Simulation(*_pile(), STIFF, dt=1.1 * crit)
    probe.dt = 1.1 * crit  # past the guard
    probe.run(10_000)
    assert np.all(np.isfinite(probe.p.x)) and np.all(np.isfinite(probe.p.vz))
    assert probe.p.z.max() < 0.16 and probe.p.z.min() > 0.0
    probe.check_energy()
