"""Engine-level laws: neighbour lists, momentum, history, statics, removal, checkpoints."""
import math

import numba
import numpy as np
import pytest

from leakdem.dem import ContactModel, Particles, Simulation, Walls
from leakdem.dem import partition
from leakdem.dem.packing import lattice_fill
from leakdem.errors import ConfigError, InstabilityError

RHO = 1800.0


def _box(width, height, frictionless_sides=False):
    walls = Walls()
    mu = 0.0 if frictionless_sides else None
    walls.add_segment("bottom", 0.0, 0.0, width, 0.0)
    walls.add_segment("left", 0.0, 0.0, 0.0, height, friction=mu, rolling_friction=mu)
    walls.add_segment("right", width, 0.0, width, height, friction=mu, rolling_friction=mu)
    return walls


def _pile(seed=1, width=0.3, height=0.4, rmin=0.006, rmax=0.009, **kw):
    rng = np.random.default_rng(seed)
    x, z, r = lattice_fill(0.0, width, 0.0, height, rmin, rmax, rng)
    p = Particles.create(x, z, r, RHO, vx=rng.normal(0, 0.05, x.size), vz=rng.normal(0, 0.05, x.size))
    return p, _box(width, height + 0.2, **kw)


def test_neighbour_list_matches_brute_force():
    rng = np.random.default_rng(3)
    n = 400
    x = rng.uniform(0, 0.5, n)
    z = rng.uniform(0, 0.5, n)
    r = rng.uniform(0.006, 0.009, n)
    skin = 0.004
    cell = 2 * r.max() + skin
    ncx = ncz = int(math.ceil(0.5 / cell))
    order, cell_start, cell_of = partition.cell_sort(x, z, np.ones(n, bool), 0.0, 0.0, cell, ncx, ncz)
    xs, zs, rs = x[order], z[order], r[order]
    nb_start, nb_j = partition.build_pairs(xs, zs, rs, cell_of, cell_start, ncx, ncz, skin)
    got = set()
    for a in range(n):
        for k in range(nb_start[a], nb_start[a + 1]):
            got.add((min(order[a], order[nb_j[k]]), max(order[a], order[nb_j[k]])))
    assert got == partition.brute_force_pairs(x, z, r, skin)
    # The sort is a permutation: every particle exactly once.
    assert np.array_equal(np.sort(order), np.arange(n))


def test_momentum_of_isolated_cluster_is_conserved():
    rng = np.random.default_rng(5)
    x, z, r = lattice_fill(0.0, 0.2, 0.0, 0.2, 0.006, 0.009, rng, spacing_factor=0.98)
    p = Particles.create(x, z, r, RHO, vx=rng.normal(0, 0.2, x.size), vz=rng.normal(0, 0.2, x.size),
                         w=rng.normal(0, 5, x.size))
    sim = Simulation(p, Walls(), ContactModel(), gravity=(0.0, 0.0))
    px0 = np.sum(p.m * p.vx)
    pz0 = np.sum(p.m * p.vz)
    scale = np.sum(p.m * np.hypot(p.vx, p.vz))
    sim.run(3000)
    assert sim.n_rebuilds > 1
    q = sim.p
    assert abs(np.sum(q.m * q.vx) - px0) < 1e-12 * scale
    assert abs(np.sum(q.m * q.vz) - pz0) < 1e-12 * scale


def test_contact_history_survives_rebuild_and_reordering():
    """Forcing a rebuild (with re-sort) every 20 steps must not change the trajectory,
    while dropping the history at each rebuild must."""
    def settled():
        p, walls = _pile(seed=2, width=0.2, height=0.2)
        sim = Simulation(p, walls, ContactModel(), local_damping=0.7)
        sim.run(4000)
        sim.set_local_damping(0.0)
        return sim

    def run(sim, every=None, drop=False):
        ids0 = sim.p.ids.copy()
        for _ in range(40):
            sim.run(20)
            if every:
                if drop:
                    sim.hist[:] = 0.0
                sim.rebuild()
        order = np.argsort(sim.p.ids)
        return sim.p.x[order], sim.p.z[order], ids0

    ref = settled()
    x_ref, z_ref, _ = run(ref)
    forced = settled()
    x_f, z_f, _ = run(forced, every=True)
    dropped = settled()
    x_d, z_d, _ = run(dropped, every=True, drop=True)
    assert forced.n_rebuilds > ref.n_rebuilds + 30
    err = max(np.abs(x_f - x_ref).max(), np.abs(z_f - z_ref).max())
    err_drop = max(np.abs(x_d - x_ref).max(), np.abs(z_d - z_ref).max())
    assert err < 1e-9  # only round-off from the changed summation order
    assert err_drop > 1e3 * max(err, 1e-13)


def test_history_follows_a_pair_whose_index_order_swaps():
    """A pair turned by 180 degrees between two rebuilds is stored the other way round
    (its lower disk sorts first). Rigid rotation leaves each body's moment unchanged and
    turns each force vector by 180 degrees; before the fix the rolling moment on both
    bodies changed sign."""
    p = Particles.create(np.zeros(2), np.array([0.0, 0.0179]), np.full(2, 0.009), RHO)
    sim = Simulation(p, Walls(), ContactModel(), gravity=(0.0, 0.0), domain=(-1, 1, -1, 1))
    sim.hist[0] = (0.02, 0.001)  # shear force (N) and rolling moment (N m), below their caps
    sim._evaluate_forces()

    def per_id(s):
        a, b = (int(v) for v in s.p.ids)
        return {a: (-s.out[0, 0], -s.out[0, 1], s.out[0, 2]), b: (s.out[0, 0], s.out[0, 1], s.out[0, 3])}

    before = per_id(sim)
    lower, upper = np.argsort(sim.p.z)
    sim.p.z[lower], sim.p.z[upper] = 0.0179, 0.0
    sim.rebuild()
    assert int(sim.p.ids[0]) != int(np.argmin(p.z))  # the stored order did swap
    after = per_id(sim)
    for pid in before:
        fx0, fz0, t0 = before[pid]
        fx1, fz1, t1 = after[pid]
        assert t1 == pytest.approx(t0, rel=1e-12)
        assert (fx1, fz1) == pytest.approx((-fx0, -fz0), rel=1e-12)


def test_settled_column_bottom_force_equals_weight():
    # The law holds at rest. How long a packing creeps differs from one packing to the
    # next: this one rests (ratio 2e-7) at 160k steps; the seed-4 packing used before the
    # rolling-moment history fix still crept at 1e-4 after 400k steps.
    p, walls = _pile(seed=1, width=0.15, height=0.5, frictionless_sides=True)
    weight = p.m.sum() * 9.81
    sim = Simulation(p, walls, ContactModel(), local_damping=0.7)
    sim.run(160000)
    assert sim.unbalanced_force_ratio() < 1e-5
    fz = -sim.wall_force("bottom")[1]
    assert fz == pytest.approx(weight, rel=0.005)


def test_removal_through_pipe_opening_conserves_mass():
    rng = np.random.default_rng(7)
    width, height = 0.6, 0.6
    xc, zc, rp = 0.3, 0.15, 0.1

    def in_pipe(x, z, r):
        return np.hypot(x - xc, z - zc) < rp + r + 1e-3

    x, z, r = lattice_fill(0.0, width, 0.0, height, 0.006, 0.009, rng, exclude=in_pipe)
    p = Particles.create(x, z, r, RHO)
    walls = _box(width, height + 0.3)
    walls.add_pipe("pipe", xc, zc, rp, opening_width=0.06)
    m0 = p.m.sum()
    sim = Simulation(p, walls, ContactModel())
    sim.run(20000)
    log = sim.removed_log()
    assert log["id"].size > 20
    assert np.all(log["kind"] == 1)
    assert np.all(np.hypot(log["x"] - xc, log["z"] - zc) < rp)
    remaining = sim.p.m[sim.p.alive].sum()
    assert remaining + log["mass"].sum() == pytest.approx(m0, rel=1e-12)
    assert len(set(log["id"].tolist())) == log["id"].size  # each logged once


def test_checkpoint_resume_is_bit_identical(tmp_path):
    def fresh():
        p, walls = _pile(seed=8, width=0.2, height=0.25)
        return Simulation(p, walls, ContactModel(), local_damping=0.0)

    whole = fresh()
    whole.run(3000)
    part = fresh()
    part.run(1500)
    path = tmp_path / "ckpt.h5"
    part.save_checkpoint(path)
    del part
    resumed = Simulation.load_checkpoint(path)
    resumed.run(1500)
    assert resumed.step == whole.step
    for name in ("x", "z", "vx", "vz", "w", "ids"):
        assert np.array_equal(getattr(resumed.p, name), getattr(whole.p, name)), name
    assert np.array_equal(resumed.hist, whole.hist)


def test_identical_output_for_one_and_two_threads():
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs two threads")
    out, before = [], numba.get_num_threads()
    for threads in (1, 2):
        numba.set_num_threads(threads)
        p, walls = _pile(seed=9, width=0.2, height=0.2)
        sim = Simulation(p, walls, ContactModel())
        sim.run(2000)
        out.append((sim.p.x.copy(), sim.p.vz.copy()))
    numba.set_num_threads(before)
    assert np.array_equal(out[0][0], out[1][0])
    assert np.array_equal(out[0][1], out[1][1])


def test_timestep_above_critical_is_refused():
    p, walls = _pile(seed=1, width=0.1, height=0.1)
    probe = Simulation(p, walls, ContactModel())
    with pytest.raises(ConfigError, match="dem.dt"):
        Simulation(p, walls, ContactModel(), dt=1.1 * probe.dt_critical)


@pytest.mark.parametrize("factor, stable", [(0.9, True), (5.0, False)])
def test_stiff_contacts_at_the_critical_step(factor, stable):
    """With E* x 100, 0.9 x the critical estimate stays bounded; a step well beyond it
    (forced past the guard) is caught by the instability detector, naming the particle."""
    model = ContactModel(e_star=5e9)
    p, walls = _pile(seed=3, width=0.15, height=0.15)
    sim = Simulation(p, walls, model, timestep_safety=0.9)
    if stable:
        sim.run(5000)
        assert np.all(np.isfinite(sim.p.x))
        assert sim.p.z.max() < 0.4
    else:
        sim.dt = factor * sim.dt_critical
        with pytest.raises(InstabilityError, match="particle id"):
            sim.run(20000)


def test_servo_wall_holds_target_force():
    p, walls = _pile(seed=6, width=0.2, height=0.14, frictionless_sides=True)
    walls.add_segment("top", 0.0, 0.15, 0.2, 0.15, friction=0.0, rolling_friction=0.0)
    sim = Simulation(p, walls, ContactModel(), local_damping=0.7)
    target = 20e3 * 0.2  # 20 kPa over 0.2 m
    sim.set_servo("top", target, direction=(0.0, -1.0), gain=2e-5, vmax=0.2)
    sim.run(40000)
    forces = []
    sim.run(2000, observers=[(100, lambda s: forces.append(s.wall_force("top")[1]))])
    assert np.allclose(forces, target, rtol=0.02)
