"""The contact law against analytic results: restitution, energy, friction, rolling."""
import math

import numpy as np
import pytest

from leakdem.dem import ContactModel, Particles, Simulation, Walls

RHO = 1800.0
R = 0.0075


def _impact_velocity_ratio(model, on_wall, safety=0.1):
    v0 = 0.1
    if on_wall:
        p = Particles.create([0.0], [R + 1e-4], [R], RHO, vz=[-v0])
        walls = Walls()
        walls.add_segment("floor", -1.0, 0.0, 1.0, 0.0)
    else:
        p = Particles.create([0.0, 2 * R + 2e-4], [0.0, 0.0], [R, R], RHO, vx=[v0, -v0])
        walls = Walls()
    sim = Simulation(p, walls, model, gravity=(0.0, 0.0), timestep_safety=safety)
    sim.run(int(0.02 / sim.dt))
    if on_wall:
        return sim.p.vz[0] / v0
    order = np.argsort(sim.p.ids)
    vx = sim.p.vx[order]
    return (vx[1] - vx[0]) / (2 * v0)


@pytest.mark.parametrize("safety", [0.1, 0.2])
@pytest.mark.parametrize("on_wall", [False, True], ids=["disk-disk", "disk-wall"])
def test_restitution_matches_damping_ratio(on_wall, safety):
    """e = exp(-pi b / sqrt(1 - b^2)) = 0.527 for b = 0.2, within 2 %.

    At coarser steps (the default 0.8 x critical gives about 7 steps per contact) the
    contact duration is quantised and e is off by up to 7 %; README lists the trade.
    """
    model = ContactModel(normal_damping=0.2, shear_damping=0.2)
    expected = math.exp(-math.pi * 0.2 / math.sqrt(1 - 0.04))
    assert expected == pytest.approx(0.527, abs=5e-4)
    e = _impact_velocity_ratio(model, on_wall, safety)
    assert e == pytest.approx(expected, rel=0.02)


def test_undamped_impacts_conserve_energy():
    """A disk bouncing between two walls 100 times without damping keeps its energy.

    Leapfrog's energy error per impact scales as (omega dt)^2 (the overlap at first
    detection), so this runs at 2 % of the critical step; at the default step an undamped
    impact gains about 0.4 % (see README), negligible beside the 72 % that damping 0.2 takes.
    """
    model = ContactModel(normal_damping=0.0, shear_damping=0.0)
    gap = 2 * R + 1e-4
    p = Particles.create([0.0], [gap / 2], [R], RHO, vz=[1.0])
    walls = Walls()
    walls.add_segment("floor", -1.0, 0.0, 1.0, 0.0)
    walls.add_segment("roof", -1.0, gap, 1.0, gap)
    sim = Simulation(p, walls, model, gravity=(0.0, 0.0), timestep_safety=0.02)
    e0 = sim.kinetic_energy()
    impacts = [0]
    last = [1.0]

    def count(s):
        v = s.p.vz[0]
        if abs(v) > 0.99 and v * last[0] < 0:
            impacts[0] += 1
        if abs(v) > 0.99:
            last[0] = v

    while impacts[0] < 100:
        sim.run(2000, observers=[(1, count)])
    while abs(sim.p.vz[0]) < 0.99 or abs(sim.p.z[0] - gap / 2) > 2e-5:
        sim.run(1)  # stop in free flight, where all energy is kinetic
    assert sim.kinetic_energy() == pytest.approx(e0, rel=1e-3)


def _disk_on_incline(theta_deg, model, seconds=0.5):
    """A disk resting on a floor with gravity tilted by theta (an incline)."""
    th = math.radians(theta_deg)
    g = (9.81 * math.sin(th), -9.81 * math.cos(th))
    m = RHO * math.pi * R * R
    kn = 2 * model.e_star
    z0 = R - m * 9.81 * math.cos(th) / kn  # static overlap
    p = Particles.create([0.0], [z0], [R], RHO)
    walls = Walls()
    walls.add_segment("floor", -10.0, 0.0, 10.0, 0.0)
    sim = Simulation(p, walls, model, gravity=g)
    sim.run(int(seconds / sim.dt))
    return sim


def test_rolling_resistance_holds_below_its_limit():
    # tan(15 deg) = 0.268 < min(mu, mu_r) = 0.3: the disk stays at rest.
    sim = _disk_on_incline(15.0, ContactModel(friction=0.3, rolling_friction=0.3))
    assert abs(sim.p.x[0]) < 1e-3 * R
    assert abs(sim.p.vx[0]) < 1e-4


def test_rolling_resistance_gives_way_above_its_limit():
    # tan(18 deg) = 0.325 > 0.3: the disk rolls down without slipping.
    seconds = 0.5
    th = math.radians(18.0)
    sim = _disk_on_incline(18.0, ContactModel(friction=0.3, rolling_friction=0.3), seconds)
    # Rolling with a limiting resistance moment mu_r R Fn: a = (g sin - mu_r g cos) / 1.5.
    a = 9.81 * (math.sin(th) - 0.3 * math.cos(th)) / 1.5
    assert sim.p.vx[0] == pytest.approx(a * seconds, rel=0.05)
    assert sim.p.vx[0] == pytest.approx(-sim.p.w[0] * R, rel=1e-3)  # no slip


def test_free_rolling_without_resistance_does_not_slip():
    seconds = 0.5
    th = math.radians(5.0)
    sim = _disk_on_incline(5.0, ContactModel(friction=0.3, rolling_friction=0.0), seconds)
    a = 9.81 * math.sin(th) / 1.5  # solid disk: I = m R^2 / 2
    assert sim.p.vx[0] == pytest.approx(a * seconds, rel=0.02)
    assert sim.p.vx[0] == pytest.approx(-sim.p.w[0] * R, rel=1e-3)


@pytest.mark.parametrize("ratio", [0.9, 1.1])
def test_coulomb_sliding_limit(ratio):
    """A disk that cannot roll (high mu_r) sticks below tan(theta) = mu and slides above it
    with the Coulomb acceleration g (sin - mu cos)."""
    mu = 0.3
    theta = math.degrees(math.atan(ratio * mu))
    seconds = 0.4
    model = ContactModel(friction=mu, rolling_friction=10.0, shear_damping=0.0)
    sim = _disk_on_incline(theta, model, seconds)
    th = math.radians(theta)
    if ratio < 1:
        assert abs(sim.p.vx[0]) < 1e-4
    else:
        a = 9.81 * (math.sin(th) - mu * math.cos(th))
        assert sim.p.vx[0] == pytest.approx(a * seconds, rel=0.01)
        assert abs(sim.p.w[0]) * R < 1e-2 * sim.p.vx[0]  # slides, does not roll


def test_shear_dashpot_slip_off_mode_removes_viscous_friction():
    """PFC dp_mode 2: no shear dashpot while sliding, so the Coulomb law holds exactly."""
    mu = 0.3
    theta = math.degrees(math.atan(1.3 * mu))
    seconds = 0.3
    model = ContactModel(friction=mu, rolling_friction=10.0, dashpot_mode="slip_off")
    sim = _disk_on_incline(theta, model, seconds)
    th = math.radians(theta)
    a = 9.81 * (math.sin(th) - mu * math.cos(th))
    assert sim.p.vx[0] == pytest.approx(a * seconds, rel=0.01)
