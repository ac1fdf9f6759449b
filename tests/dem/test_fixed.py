"""Fixed bodies: what is held stops being integrated, and nothing else changes.

Laws checked: a fixed floor carries what rests on it (force on the fixed bodies plus the
side walls = weight, 0.5 %) without moving; skipping the fixed bodies no moving body
touches is exact (bit for bit against gathering every body every step, also when an
external force changes under them); one and two threads agree bit for bit; each thread's
range holds an equal share of the moving bodies. A state written while sleeping bodies
existed (motion code 1, calm counters and remembered forces) loads with every such body
awake.
"""
import h5py
import numba
import numpy as np
import pytest

from leakdem.dem import ContactModel, Particles, Simulation, Walls
from leakdem.dem import kernels
from leakdem.dem.packing import lattice_fill
from leakdem.errors import ConfigError

RHO = 2650.0


def _settled(seed=3, width=0.2, height=0.2, steps=30000):
    rng = np.random.default_rng(seed)
    x, z, r = lattice_fill(0.0, width, 0.0, height, 0.006, 0.009, rng)
    walls = Walls()
    walls.add_segment("bottom", 0.0, 0.0, width, 0.0)
    walls.add_segment("left", 0.0, 0.0, 0.0, height + 0.1, friction=0.0, rolling_friction=0.0)
    walls.add_segment("right", width, 0.0, width, height + 0.1, friction=0.0, rolling_friction=0.0)
    sim = Simulation(Particles.create(x, z, r, RHO), walls, ContactModel(), local_damping=0.7)
    sim.run(steps)
    sim.set_local_damping(0.0)
    return sim


@pytest.fixture(scope="module")
def settled_state(tmp_path_factory):
    path = tmp_path_factory.mktemp("fixed") / "settled.h5"
    _settled().save_checkpoint(path)
    return path


def test_fixed_floor_carries_the_weight_without_moving():
    # A floor of fixed disks on a line, free disks settled on it; no walls below.
    rf = 0.008
    xf = np.arange(rf, 0.2, 2 * rf)
    rng = np.random.default_rng(2)
    x, z, r = lattice_fill(0.0, 0.2, 2 * rf + 0.001, 0.09, 0.006, 0.009, rng)
    n_fix = xf.size
    p = Particles.create(np.r_[xf, x], np.r_[np.full(n_fix, rf), z], np.r_[np.full(n_fix, rf), r], RHO,
                         fixed=np.r_[np.ones(n_fix, bool), np.zeros(x.size, bool)])
    walls = Walls()
    walls.add_segment("left", 0.0, 0.0, 0.0, 0.3, friction=0.0, rolling_friction=0.0)
    walls.add_segment("right", 0.2, 0.0, 0.2, 0.3, friction=0.0, rolling_friction=0.0)
    sim = Simulation(p, walls, ContactModel(), local_damping=0.7)
    fixed_ids = sim.p.ids[sim.p.motion == kernels.FIXED]
    x0 = np.sort(sim.p.x[sim.p.motion == kernels.FIXED])
    sim.run(40000)
    fixed = sim.p.motion == kernels.FIXED
    assert np.array_equal(np.sort(sim.p.ids[fixed]), np.sort(fixed_ids))
    assert np.array_equal(np.sort(sim.p.x[fixed]), x0)
    free = sim.p.alive & ~fixed
    weight = float(sim.p.m[free].sum()) * 9.81
    assert sim.unbalanced_force_ratio() < 1e-3
    # At rest the supports carry the weight: the contact force on the fixed bodies (their
    # net force less their own gravity, which is never integrated) plus what the side
    # walls take through their dashpots and friction.
    f_on_fixed = float((sim.p.fz[fixed] + sim.p.m[fixed] * 9.81).sum())
    f_walls = sim.wall_force("left")[1] + sim.wall_force("right")[1]
    assert -(f_on_fixed + f_walls) == pytest.approx(weight, rel=0.005)
    assert -f_on_fixed > 0.95 * weight


def _bed_with_a_fixed_base(path, every_body_every_step, steps=4000):
    """The settled bed with its lower 60 % fixed; at step 2000 an upward body force of
    half the weight appears in place (as the seepage coupling writes it) on the left half,
    fixed bodies included, and the right wall starts to move away. ``every_body_every_step``
    makes each step gather every body's forces and visit every row, the work the
    still-body shortcut skips."""
    sim = Simulation.load_checkpoint(path)
    sim.fix(sim.p.z < 0.12)
    for s in range(steps):
        if s == 2000:
            left = sim.p.x < 0.1
            sim.p.ext_fz[left] = 0.5 * sim.p.m[left] * 9.81
            sim.set_wall_velocity("right", 0.05, 0.0)
        if every_body_every_step:
            sim._regather = True
        sim.run(1)
    return sim


def test_skipping_untouched_fixed_bodies_changes_nothing(settled_state):
    # The shortcut neither reads the contacts of a fixed body no moving body touches nor
    # visits its neighbour-list row; the run must equal one that reads every body every
    # step, bit for bit, also when an external force changes under fixed bodies.
    sims = [_bed_with_a_fixed_base(settled_state, every) for every in (False, True)]
    fixed = sims[0].p.motion == kernels.FIXED
    assert np.count_nonzero(fixed) > 0.5 * sims[0].n_alive  # the shortcut had work to skip
    assert sims[0].n_awake == sims[0].n_alive - np.count_nonzero(fixed & sims[0].p.alive)
    for name in ("x", "z", "vx", "vz", "w", "fx", "fz", "tq", "motion"):
        assert np.array_equal(getattr(sims[0].p, name), getattr(sims[1].p, name)), name
    assert np.array_equal(sims[0].hist, sims[1].hist)
    assert np.array_equal(sims[0].out, sims[1].out)


def test_fixed_bodies_are_bit_identical_for_one_and_two_threads(settled_state):
    before = numba.get_num_threads()
    try:
        out = []
        for n in (1, 2):
            numba.set_num_threads(n)
            out.append(_bed_with_a_fixed_base(settled_state, False, steps=2500))
    finally:
        numba.set_num_threads(before)
    for name in ("x", "z", "vx", "vz", "w", "fx", "fz", "tq"):
        assert np.array_equal(getattr(out[0].p, name), getattr(out[1].p, name)), name


def test_a_state_written_with_sleeping_bodies_loads_them_awake(settled_state, tmp_path):
    # Earlier versions wrote motion code 1 (asleep) and the sleep bookkeeping arrays.
    old = tmp_path / "old.h5"
    old.write_bytes(settled_state.read_bytes())
    with h5py.File(old, "r+") as f:
        g = f["state/particles"]
        n = g["x"].shape[0]
        motion = g["motion"][()]
        motion[: n // 2] = 1
        g["motion"][...] = motion
        for name in ("calm", "x_calm", "z_calm", "fx_sleep", "fz_sleep", "tq_sleep"):
            g.create_dataset(name, data=np.ones(n))
        f["state/engine"].attrs["sleep_enabled"] = True
    sim = Simulation.load_checkpoint(old)
    assert np.all(sim.p.motion == kernels.AWAKE) and sim.n_awake == sim.n_alive
    ref = Simulation.load_checkpoint(settled_state)
    sim.run(200)
    ref.run(200)
    assert np.array_equal(sim.p.x, ref.p.x) and np.array_equal(sim.p.z, ref.p.z)


def test_bad_fixed_masks_are_refused():
    with pytest.raises(ConfigError, match="particles.fixed"):
        Particles.create(np.zeros(3), np.zeros(3), np.ones(3), RHO, fixed=np.ones(2, bool))
    with pytest.raises(ConfigError, match="particles.vz"):
        Particles.create(np.zeros(2), np.zeros(2), np.ones(2), RHO, vz=np.ones(2), fixed=np.ones(2, bool))
    sim = Simulation(Particles.create(np.array([0.0, 3.0]), np.zeros(2), np.ones(2), RHO), Walls(), ContactModel())
    with pytest.raises(ConfigError, match="fix.mask"):
        sim.fix(np.ones(3, bool))


@pytest.mark.parametrize("k", [1, 2, 3, 8])
@pytest.mark.parametrize("n_awake_end", [0, 1, 3000])
def test_thread_ranges_share_the_moving_bodies_equally(k, n_awake_end):
    # Moving bodies at one end of the index range plus a few scattered, the rest fixed;
    # each thread's contiguous range must hold an equal share of them (within one).
    n = 10_000
    rng = np.random.default_rng(5)
    motion = np.full(n, kernels.FIXED, np.int8)
    motion[n - n_awake_end:] = kernels.AWAKE
    if n_awake_end:
        motion[rng.integers(0, n - n_awake_end, 200)] = kernels.AWAKE
    parts = np.empty(k + 1, np.uint64)
    total = kernels._balance(motion, parts)
    cuts = parts.astype(np.int64)
    assert cuts[0] == 0 and cuts[-1] == n and np.all(np.diff(cuts) >= 0)
    shares = [np.count_nonzero(motion[cuts[c]:cuts[c + 1]] == kernels.AWAKE) for c in range(k)]
    assert sum(shares) == total == np.count_nonzero(motion == kernels.AWAKE)
    assert max(shares) - min(shares) <= 1
    kernels._even(n, parts)
    assert np.array_equal(parts, (n * np.arange(k + 1)) // k)
