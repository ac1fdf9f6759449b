"""A contact material per particle (``Particles.material``, ``Materials``): one material
is exactly the engine as it was; a pair of materials follows the mixing rule in the
kernels, in the critical step and in analytic checks (Coulomb sliding, restitution)."""
import math
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from leakdem.dem import ContactModel, Particles, Simulation, Walls, critical_timestep
from leakdem.dem import law as laws
from leakdem.dem.model import MIXING, Materials, mix_lammps
from leakdem.errors import ConfigError

sys.path.insert(0, str(Path(__file__).parent))
import _material_scene as scene  # noqa: E402

# sha256 of (x, z, vx, vz, w) by id after scene.STEPS steps of scene.build(), computed
# with the engine of commit 205d817 (one contact model, no material table): 43 rebuilds.
REFERENCE_205D817 = "cba5e04baa0a355690ddf4b51b62954dae1cbb309b7bbdbdff06b7898fdae32e"
G = 9.81


def test_one_material_is_bit_identical_to_the_engine_before_materials():
    sim = scene.build()
    sim.run(scene.STEPS)
    assert sim.n_rebuilds > 10
    assert scene.digest(sim) == REFERENCE_205D817


def test_a_table_of_two_equal_materials_runs_the_same_arithmetic():
    """The table path (n_mat = 2, rows looked up per contact) with two copies of one
    model, half the disks each, gives the one-material result bit for bit."""
    mat = np.arange(300) % 2
    sim = scene.build(Materials((scene.MODEL, scene.MODEL)), material=mat)
    sim.run(scene.STEPS)
    assert scene.digest(sim) == REFERENCE_205D817


def test_mixing_rule_is_lammps_geometric_mean():
    a = ContactModel(e_star=4e7, friction=0.2, rolling_friction=0.1, normal_damping=0.1, stiffness_ratio=1.5)
    b = ContactModel(e_star=1e7, friction=0.8, rolling_friction=0.4, normal_damping=0.4, stiffness_ratio=3.0)
    m = mix_lammps(a, b)
    assert MIXING["lammps"] is mix_lammps
    for k in ("e_star", "friction", "rolling_friction", "normal_damping", "stiffness_ratio", "shear_damping"):
        assert getattr(m, k) == pytest.approx(math.sqrt(getattr(a, k) * getattr(b, k)), rel=1e-14), k
    # Hertz: hertz/material's effective modulus, the harmonic form of E*.
    ha = ContactModel(law="hertz_mindlin", e_star=4e9)
    hb = ContactModel(law="hertz_mindlin", e_star=1e9)
    assert mix_lammps(ha, hb).e_star == pytest.approx(2.0 / (1 / 4e9 + 1 / 1e9), rel=1e-14)
    mats = Materials((a, b))
    t = mats.table()
    assert t.shape == (4, laws.N_COEF)
    assert np.array_equal(t[0], a.coefficients()) and np.array_equal(t[3], b.coefficients())
    assert np.array_equal(t[1], m.coefficients()) and np.array_equal(t[2], m.coefficients())
    # An explicit interface wins over the rule, both orders.
    own = ContactModel(friction=0.05)
    t2 = Materials((a, b), interfaces={(1, 0): own}).table()
    assert np.array_equal(t2[1], own.coefficients()) and np.array_equal(t2[2], own.coefficients())


@pytest.mark.parametrize("key, value", [("law", "hertz_mindlin"), ("dashpot_mode", "slip_off")])
def test_materials_refuse_a_second_law_or_dashpot_mode(key, value):
    with pytest.raises(ConfigError, match=rf"materials\[1\]\.{key}"):
        Materials((ContactModel(), ContactModel(**{key: value, "e_star": 5e9})))


def test_material_index_out_of_table_is_refused():
    p = Particles.create([0.0, 1.0], [0.0, 0.0], [0.1, 0.1], 1000.0, material=[0, 2])
    with pytest.raises(ConfigError, match="particles.material"):
        Simulation(p, Walls(), Materials((ContactModel(), ContactModel())))
    with pytest.raises(ConfigError, match="particles.material"):
        Particles.create([0.0], [0.0], [0.1], 1000.0, material=[-1])


def test_critical_step_takes_the_stiffest_pair_row():
    """Bodies all of a soft material, whose interface with a stiff one is stiff: the
    step is the stiff material's (a body may meet the other material any time)."""
    soft, stiff = ContactModel(e_star=1e6), ContactModel(e_star=1e8)
    p = Particles.create([0.0, 1.0], [0.0, 0.0], [0.01, 0.012], 2000.0)
    dt_soft = critical_timestep(p, soft)
    dt_stiff = critical_timestep(p, stiff)
    assert dt_stiff == pytest.approx(0.1 * dt_soft, rel=1e-12)  # sqrt(E* ratio 100)
    assert critical_timestep(p, Materials((soft, stiff))) == pytest.approx(
        critical_timestep(p, ContactModel(e_star=1e7)), rel=1e-12)  # geometric mean row
    assert critical_timestep(p, Materials((soft, soft), interfaces={(0, 1): stiff})) == pytest.approx(dt_stiff, rel=1e-12)
    assert critical_timestep(p, Materials((stiff, soft))) == pytest.approx(dt_stiff, rel=1e-12)


# ---------------------------------------------------------------- Coulomb sliding, A on B
MU_A, MU_B = 0.2, 0.8  # mixed: mu_AB = 0.4, atan = 21.80 deg (arithmetic 0.5: 26.6 deg)
R_A, R_B = 0.005, 1.0  # a disk of A on a fixed disk of B 200 x larger: a locally flat slope


def _slide(theta_deg, t_end=0.06):
    """Disk A resting on fixed disk B, gravity tilted by theta from the line of centres
    (a slope of theta); returns (times, speed along the slope)."""
    th = math.radians(theta_deg)
    model = dict(e_star=5e8, rolling_friction=2.0, dashpot_mode="slip_off")
    mats = Materials((ContactModel(friction=MU_A, **model), ContactModel(friction=MU_B, **model)))
    pa = Particles.create([0.0], [0.0], [R_A], 2000.0)
    kn = mats.stiffness(laws.PAIR, R_A, R_B, mat_a=0, mat_b=1)[0][0]
    ov = float(pa.m[0]) * G * math.cos(th) / kn  # at rest at the equilibrium overlap
    p = Particles.create([0.0, 0.0], [0.0, -(R_A + R_B - ov)], [R_A, R_B], 2000.0, material=[0, 1],
                         fixed=[False, True])
    sim = Simulation(p, Walls(), mats, timestep_safety=0.2, gravity=(G * math.sin(th), -G * math.cos(th)),
                     domain=(-0.5, 0.5, -2.5, 0.5))
    ts, vs = [], []

    def rec(s):
        i = int(np.nonzero(s.p.ids == 0)[0][0])
        ts.append(s.time)
        vs.append(s.p.vx[i])
    sim.run(int(t_end / sim.dt), observers=[(20, rec)])
    return np.array(ts), np.array(vs)


@pytest.mark.parametrize("theta_deg", [20.3, 23.3])
def test_disk_slides_on_another_material_iff_tan_theta_exceeds_mixed_friction(theta_deg):
    """Coulomb: A sticks on B for tan(theta) < mu_AB = sqrt(mu_A mu_B) = 0.4 and slides at
    g (sin - mu_AB cos) above it (rolling held by mu_r = 2 > tan theta R / Rbar). The
    angles are 7 % of mu below / above the threshold; the sliding acceleration is
    within 3 % of Coulomb's (the slope steepens by s / R_B as the disk moves)."""
    mu = mix_lammps(ContactModel(friction=MU_A), ContactModel(friction=MU_B)).friction
    assert mu == pytest.approx(0.4, rel=1e-12)
    th = math.radians(theta_deg)
    ts, vs = _slide(theta_deg)
    if math.tan(th) < mu:
        assert abs(vs[-1]) < 1e-4  # stuck: the shear spring holds (m/s)
    else:
        win = ts > 0.01
        a = np.polyfit(ts[win], vs[win], 1)[0]
        assert a == pytest.approx(G * (math.sin(th) - mu * math.cos(th)), rel=0.03)


def test_restitution_of_an_impact_of_two_materials_is_the_mixed_dashpots():
    """Linear spring-dashpot: e = exp(-pi b / sqrt(1 - b^2)) with the mixed damping ratio
    b_AB = sqrt(0.1 x 0.4) = 0.2 (e = 0.527; arithmetic 0.25 would give 0.445), whatever
    the mixed stiffness; within 2 % at 0.1 x the critical step (the test_contact_laws band)."""
    a = ContactModel(e_star=5e7, normal_damping=0.1, friction=0.3, rolling_friction=0.0)
    b = ContactModel(e_star=1e7, normal_damping=0.4, friction=0.3, rolling_friction=0.0)
    mats = Materials((a, b))
    r, v0 = 0.0075, 0.1
    p = Particles.create([0.0, 2.3 * r + 2e-4], [0.0, 0.0], [r, 1.3 * r], 1800.0, vx=[v0, -v0], material=[0, 1])
    sim = Simulation(p, Walls(), mats, gravity=(0.0, 0.0), timestep_safety=0.1)
    m0, m1 = p.m.copy()
    sim.run(int(0.02 / sim.dt))
    vx = sim.p.vx[np.argsort(sim.p.ids)]
    e = (vx[1] - vx[0]) / (2 * v0)
    expected = mats.pair(0, 1).restitution
    assert expected == pytest.approx(math.exp(-math.pi * 0.2 / math.sqrt(1 - 0.04)), rel=1e-12)
    assert e == pytest.approx(expected, rel=0.02)
    assert m0 * vx[0] + m1 * vx[1] == pytest.approx(m0 * v0 - m1 * v0, abs=1e-12)


def test_two_layer_column_of_different_stiffness_carries_its_weight(tmp_path):
    """A settled column, a stiff layer under a layer 10 x softer (mixed at the
    interface): the floor carries the weight of every disk (statics, within 0.5 %), the
    soft layer's contacts overlap more (same load order, softer springs), and the
    state's materials survive a checkpoint."""
    rng = np.random.default_rng(3)
    nx, nz, r0 = 8, 16, 0.005
    gx, gz = np.meshgrid((np.arange(nx) + 0.5) * 2.2 * r0, (np.arange(nz) + 0.5) * 2.2 * r0)
    r = rng.uniform(0.9 * r0, 1.0 * r0, nx * nz)
    mat = (gz.ravel() > nz * 1.1 * r0).astype(int)  # top half: material 1
    p = Particles.create(gx.ravel(), gz.ravel(), r, 2000.0, material=mat)
    w = Walls()
    width = nx * 2.2 * r0
    w.add_segment("floor", 0.0, 0.0, width, 0.0)
    w.add_segment("left", 0.0, 0.0, 0.0, 1.0)
    w.add_segment("right", width, 0.0, width, 1.0)
    mats = Materials((ContactModel(e_star=5e7, friction=0.5), ContactModel(e_star=5e6, friction=0.3)))
    sim = Simulation(p, w, mats, local_damping=0.7, domain=(-0.1, 0.2, -0.1, 1.2))
    for _ in range(40):
        sim.run(1000)
        if sim.unbalanced_force_ratio() < 1e-4:
            break
    assert sim.unbalanced_force_ratio() < 1e-4
    weight = float(sim.p.m.sum()) * G
    assert -sim.wall_force("floor")[1] == pytest.approx(weight, rel=0.005)
    c = sim.contacts()
    ov = sim.p.r[c.i] + sim.p.r[c.j] - np.hypot(c.lx, c.lz)
    both = sim.p.material[c.i] + sim.p.material[c.j]
    # per unit normal force, the soft pairs yield 10 x more (kn = A E* / L)
    comp = ov / np.maximum(c.fn, 1e-30)
    assert np.median(comp[both == 2]) == pytest.approx(10 * np.median(comp[both == 0]), rel=0.2)
    path = tmp_path / "ck.h5"
    sim.save_checkpoint(path)
    back = Simulation.load_checkpoint(path)
    assert back.materials == sim.materials
    assert np.array_equal(back.p.material, sim.p.material)
    sim.run(200)
    back.run(200)
    assert np.array_equal(back.p.x, sim.p.x)


def test_a_state_written_before_materials_loads_as_one_material(tmp_path):
    sim = scene.build()
    path = tmp_path / "old.h5"
    sim.save_checkpoint(path)
    with h5py.File(path, "a") as f:  # as files written before the material field
        del f["state/particles/material"]
        del f["state/materials"]
    back = Simulation.load_checkpoint(path)
    assert back.materials.n == 1 and back.model == scene.MODEL
    assert np.all(back.p.material == 0)
