"""A bed of disks under an upward hydraulic gradient lifts at the critical gradient its
force model predicts: i_c = rho_s / rho_w (paper: no buoyancy) and
i_c = (1 - n) (rho_s / rho_w - 1) (buoyancy + Darcy drag)."""
import numpy as np
import pytest

from leakdem.dem import ContactModel, Particles, Simulation, Walls
from leakdem.dem.packing import lattice_fill
from leakdem.measure import porosity
from leakdem.seepage.coupling import particle_force

RHO_S, RHO_W, G = 1800.0, 1000.0, 9.81


@pytest.fixture(scope="module")
def settled_column():
    rng = np.random.default_rng(11)
    width = 0.15
    x, z, r = lattice_fill(0.0, width, 0.0, 0.3, 0.006, 0.009, rng)
    walls = Walls()
    walls.add_segment("bottom", 0.0, 0.0, width, 0.0)
    walls.add_segment("left", 0.0, 0.0, 0.0, 1.0, friction=0.0, rolling_friction=0.0)
    walls.add_segment("right", width, 0.0, width, 1.0, friction=0.0, rolling_friction=0.0)
    sim = Simulation(Particles.create(x, z, r, RHO_S), walls, ContactModel(), local_damping=0.7)
    sim.run(120000)
    p = sim.p
    top = np.percentile(p.z + p.r, 95)
    n = porosity(p.x, p.z, p.r, (0.02, width - 0.02, 0.02, top - 0.03))
    return sim, n


def _response(sim0, model, i, n):
    import copy
    sim = copy.deepcopy(sim0)
    p = sim.p
    fx, fz = particle_force(model, p.r, np.zeros(len(p)), np.full(len(p), i), np.full(len(p), n), RHO_W * G)
    p.ext_fx[:] = fx
    p.ext_fz[:] = fz
    z0 = p.z[np.argsort(p.ids)]
    sim.set_local_damping(0.0)
    sim.run(8000)
    q = sim.p
    rise = np.median(q.z[np.argsort(q.ids)] - z0)  # rebuilds reorder particles: match by id
    return sim, rise


@pytest.mark.parametrize("model", ["paper", "buoyancy_drag"])
def test_bed_lifts_at_the_predicted_critical_gradient(settled_column, model):
    sim, n = settled_column
    i_c = RHO_S / RHO_W if model == "paper" else (1.0 - n) * (RHO_S / RHO_W - 1.0)
    weight = sim.p.m.sum() * G
    # Below: the bed rests; the bottom carries the weight less the seepage force.
    below, rise_below = _response(sim, model, 0.95 * i_c, n)
    fb = -below.wall_force("bottom")[1]
    assert fb > 0.02 * weight
    assert abs(rise_below) < 1e-3
    # Above: the bed lifts off the bottom.
    above, rise_above = _response(sim, model, 1.05 * i_c, n)
    assert -above.wall_force("bottom")[1] == pytest.approx(0.0, abs=1e-9 * weight)
    assert rise_above > 2e-3
