"""The hertz_mindlin law against its analytic results.

Normal: the sphere Hertz law applied to the disks (per metre of thickness),
``Fn = 4/3 E* sqrt(R*) delta^(3/2)``, tangent ``kn = 2 E* sqrt(R* delta)``; shear:
Mindlin's no-slip ``ks = 8 G* sqrt(R* delta) = 2 (1 - nu) / (2 - nu) kn``; dashpots
``2 beta sqrt(m_c k)`` on the tangent stiffnesses. Restitution: the Hertz spring with this
dashpot, ``m x'' + sqrt(6) beta sqrt(m k) x^(1/4) x' + k x^(3/2) = 0``, restitutes exactly
like a linear spring-dashpot of damping ratio ``sqrt(6/5) beta`` (Antypov & Elliott, EPL 94
(2011) 50004), independently of the impact velocity. The incline, rolling and
critical-step tests every law shares are in test_contact_laws.py.
"""
import math

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from leakdem.dem import ContactModel, Particles, Simulation, Walls
from leakdem.dem import law as laws
from leakdem.errors import InstabilityError
from test_engine import _pile

RHO = 1800.0
R = 0.0075
E_STAR = 1.0e9


def _hertz(**kw):
    return ContactModel(law="hertz_mindlin", **{"e_star": E_STAR, **kw})


def _restitution_ode(beta):
    """e of ``u'' = -u^(3/2) - sqrt(6) beta u^(1/4) u'`` from u = 0, u' = 1 (the impact
    in units where k = m = v0 = 1), integrated to 1e-12."""
    def rhs(t, y):
        u = max(y[0], 0.0)
        return [y[1], -u ** 1.5 - math.sqrt(6.0) * beta * u ** 0.25 * y[1]]

    def out(t, y):
        return y[0]
    out.terminal, out.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 50.0), [1e-14, 1.0], events=out, rtol=1e-12, atol=1e-14, method="DOP853")
    return -sol.y_events[0][0][1]


@pytest.mark.parametrize("beta", [0.05, 0.2, 0.5, 0.8])
def test_restitution_formula_solves_the_damped_hertz_oscillator(beta):
    """The table's e(beta) is the damped Hertz oscillator's: exp(-pi z / sqrt(1 - z^2)),
    z = sqrt(6/5) beta, against an independent integration of the ODE to 1e-6."""
    model = _hertz(normal_damping=beta)
    z = math.sqrt(1.2) * beta
    assert model.restitution == pytest.approx(math.exp(-math.pi * z / math.sqrt(1 - z * z)), rel=1e-14)
    assert model.restitution == pytest.approx(_restitution_ode(beta), rel=1e-6)


def test_overdamped_hertz_restitution_is_zero():
    assert _hertz(normal_damping=0.95).restitution == 0.0


def _impact(model, on_wall, v0, safety=0.1):
    if on_wall:
        p = Particles.create([0.0], [R + 1e-5], [R], RHO, vz=[-v0])
        walls = Walls()
        walls.add_segment("floor", -1.0, 0.0, 1.0, 0.0)
    else:
        p = Particles.create([0.0, 2 * R + 2e-5], [0.0, 0.0], [R, R], RHO, vx=[v0, -v0])
        walls = Walls()
    sim = Simulation(p, walls, model, gravity=(0.0, 0.0), timestep_safety=safety)
    sim.run(int(2e-5 / v0 / sim.dt) + 1)  # reach contact
    while True:
        sim.run(20)
        c = sim.contacts()
        if len(c) + c.wall_p.size == 0:
            break
    if on_wall:
        return sim.p.vz[0] / v0
    vx = sim.p.vx[np.argsort(sim.p.ids)]
    return (vx[1] - vx[0]) / (2 * v0)


@pytest.mark.parametrize("v0", [0.1, 1.0])
@pytest.mark.parametrize("beta, expected", [(0.05, 0.84170), (0.2, 0.49390)])
@pytest.mark.parametrize("on_wall", [False, True], ids=["disk-disk", "disk-wall"])
def test_impact_restitution_is_the_analytic_one_at_any_velocity(on_wall, beta, expected, v0):
    """Impacts at 0.1 and 1 m/s (overlaps 10x apart) rebound with the analytic e within
    1 % at 0.1 x the critical step (measured: within 0.5 %; 1.5-2 % at 0.3-0.8 x for
    beta = 0.2, more at larger beta, where the dashpot's half-step lag weighs more)."""
    model = _hertz(normal_damping=beta, shear_damping=beta)
    assert model.restitution == pytest.approx(expected, abs=1e-5)
    assert _impact(model, on_wall, v0) == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("nu", [0.0, 0.25, 0.45])
def test_kernel_forces_are_hertz_and_mindlin(nu):
    """The kernel's normal force is 4/3 E* sqrt(R*) delta^(3/2) (pair: R* = Ra Rb / (Ra + Rb);
    wall: R* = R), and one step of tangential sliding velocity vs or relative spin dw loads
    the shear spring by ks vs dt and the rolling spring by kr dw dt with Mindlin's
    ks = 8 G* sqrt(R* delta) (G* = G / (2 (2 - nu)), G = E / (2 (1 + nu)),
    E = 2 (1 - nu^2) E*) and kr = ks R*^2."""
    model = _hertz(poisson_ratio=nu, friction=10.0, rolling_friction=10.0, normal_damping=0.0,
                   shear_damping=0.0)
    rb = 0.7 * R
    ov = 0.004 * R
    vs, dw = 1e-3, 0.1
    p = Particles.create([0.0, R + rb - ov, 0.1], [0.0, 0.0, R - ov], [R, rb, R], RHO,
                         vz=[0.0, vs, 0.0], w=[0.0, 0.0, dw], ids=[0, 1, 2])
    walls = Walls()
    walls.add_segment("floor", 0.05, 0.0, 0.15, 0.0)
    sim = Simulation(p, walls, model, gravity=(0.0, 0.0))
    c = sim.contacts()
    rs_pair = R * rb / (R + rb)
    assert c.fn[0] == pytest.approx(4 / 3 * E_STAR * math.sqrt(rs_pair) * ov ** 1.5, rel=1e-12)
    assert c.wall_fn[0] == pytest.approx(4 / 3 * E_STAR * math.sqrt(R) * ov ** 1.5, rel=1e-12)
    g_star = (1 - nu) * E_STAR / (2 * (2 - nu))
    dt = sim.dt
    sim.run(1)
    # Pair: b moves along +z relative to a (t = (0, 1)); wall: the disk spins, its
    # contact point slides by -R w (the wall's t points along -x).
    ks_pair = 8 * g_star * math.sqrt(rs_pair * ov)
    assert sim.hist[0, 0] == pytest.approx(-ks_pair * vs * dt, rel=1e-9)
    assert sim.hist[0, 1] == 0.0
    ks_wall = 8 * g_star * math.sqrt(R * ov)
    assert sim.ws_hist[0, 0] == pytest.approx(ks_wall * (R - ov) * dw * dt, rel=1e-9)
    assert sim.ws_hist[0, 1] == pytest.approx(-ks_wall * R * R * dw * dt, rel=1e-9)


def test_stiff_hertz_pile_runs_at_the_critical_step_and_the_detector_catches_too_long_a_step():
    """A pile of stiff grains (E* = 5e10 Pa) stays bounded at 0.9 x the critical estimate;
    at 10 x (past the guard) it blows up and is stopped naming the particle."""
    model = ContactModel(law="hertz_mindlin", e_star=5e10)
    p, walls = _pile(seed=3, width=0.15, height=0.15)
    sim = Simulation(p, walls, model, timestep_safety=0.9)
    sim.run(5000)
    assert np.all(np.isfinite(sim.p.x)) and sim.p.z.max() < 0.4
    p, walls = _pile(seed=3, width=0.15, height=0.15)
    sim = Simulation(p, walls, model)
    sim.dt = 10.0 * sim.dt_critical
    with pytest.raises(InstabilityError, match="particle id"):
        sim.run(20000)


def test_hertz_checkpoint_resume_and_thread_count_are_bit_identical(tmp_path):
    def fresh():
        p, walls = _pile(seed=8, width=0.2, height=0.25)
        return Simulation(p, walls, _hertz(), local_damping=0.0)

    whole = fresh()
    whole.run(2000)
    part = fresh()
    part.run(1000)
    part.save_checkpoint(tmp_path / "ckpt.h5")
    resumed = Simulation.load_checkpoint(tmp_path / "ckpt.h5")
    assert resumed.model == _hertz()
    resumed.run(1000)
    for name in ("x", "z", "vx", "vz", "w", "ids"):
        assert np.array_equal(getattr(resumed.p, name), getattr(whole.p, name)), name
    assert np.array_equal(resumed.hist, whole.hist)
    if numba.config.NUMBA_NUM_THREADS < 2:
        return
    before = numba.get_num_threads()
    runs = []
    try:
        for threads in (1, 2):
            numba.set_num_threads(threads)
            sim = fresh()
            sim.run(2000)
            runs.append(sim)
    finally:
        numba.set_num_threads(before)
    for sim in runs:
        assert np.array_equal(sim.p.x, whole.p.x) and np.array_equal(sim.p.vz, whole.p.vz)


def test_servo_stiffness_follows_the_load():
    """The servo's wall stiffness is the law's at the overlap the load makes: Hertz
    kn = 2 E* sqrt(R delta) with 4/3 E* sqrt(R) delta^(3/2) = F; the linear law's is 2 E*."""
    model = _hertz()
    force = 500.0
    delta = (force / (4 / 3 * E_STAR * math.sqrt(R))) ** (2 / 3)
    assert model.wall_overlap(R, force) == pytest.approx(delta, rel=1e-9)
    assert model.wall_normal_stiffness(R, force) == pytest.approx(2 * E_STAR * math.sqrt(R * delta), rel=1e-9)
    assert ContactModel().wall_normal_stiffness(R, force) == 2 * ContactModel().e_star
    assert laws.HERTZ_MINDLIN == model.law_code
