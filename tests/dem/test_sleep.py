"""Sleeping and fixed bodies: what rests stops being integrated, and nothing else changes.

Laws checked: a sleeping bed keeps carrying its weight (bottom force = weight, 0.5 %),
wakes where the scene changes (a wall moving away, a neighbour removed), is bit-identical
for one and two threads and across a checkpoint, and a fixed floor carries what rests on
it (force on the fixed bodies = weight, 0.5 %) without moving.
"""
import numba
import numpy as np
import pytest

from leakdem.dem import ContactModel, Particles, Simulation, Walls
from leakdem.dem import kernels
from leakdem.dem.packing import lattice_fill
from leakdem.dem.sleep import SleepPolicy
from leakdem.errors import ConfigError

RHO = 2650.0
ON = SleepPolicy(enabled=True, displacement=1e-3, force=0.05, dwell=0.005)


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
    path = tmp_path_factory.mktemp("sleep") / "settled.h5"
    _settled().save_checkpoint(path)
    return path


def test_resting_bed_sleeps_and_keeps_carrying_its_weight(settled_state):
    sim = Simulation.load_checkpoint(settled_state)
    weight = float(sim.p.m[sim.p.alive].sum()) * 9.81
    sim.set_sleep(ON)
    sim.run(4000)
    assert sim.n_awake < 0.1 * sim.n_alive
    assert -sim.wall_force("bottom")[1] == pytest.approx(weight, rel=0.005)
    # An asleep body does not move.
    asleep = sim.p.motion == kernels.ASLEEP
    x0 = sim.p.x[asleep].copy()
    ids = sim.p.ids[asleep].copy()
    sim.run(500)
    still = np.isin(sim.p.ids, ids) & (sim.p.motion == kernels.ASLEEP)
    assert still.sum() > 0.5 * ids.size
    order = np.argsort(sim.p.ids[still])
    x1 = sim.p.x[still][order]
    assert np.array_equal(np.sort(x1), np.sort(x0[np.isin(ids, sim.p.ids[still])]))


def test_a_wall_moving_away_wakes_the_bodies_at_it(settled_state):
    sim = Simulation.load_checkpoint(settled_state)
    sim.set_sleep(ON)
    sim.run(4000)
    on_floor = np.unique(sim.ws_p[(sim.ws_wall == sim.walls.index("bottom")) & (sim.ws_out[:, 1] != 0.0)])
    ids = sim.p.ids[on_floor]
    assert ids.size > 5
    assert np.all(sim.p.motion[on_floor] == kernels.ASLEEP)
    sim.set_wall_velocity("bottom", 0.0, -0.5)
    sim.run(400)
    at = np.isin(sim.p.ids, ids)
    # The bed follows its floor down: awake and falling.
    assert np.all(sim.p.motion[at] == kernels.AWAKE)
    assert sim.p.vz[at].max() < -0.05


def test_removing_a_neighbour_wakes_the_bodies_above(settled_state):
    sim = Simulation.load_checkpoint(settled_state)
    sim.set_sleep(ON)
    sim.run(4000)
    hole = (np.abs(sim.p.x - 0.1) < 0.03) & (sim.p.z < 0.05)
    sim.delete(hole)
    sim.run(400)
    above = (np.abs(sim.p.x - 0.1) < 0.02) & (sim.p.z < 0.12)
    assert above.any()
    assert np.all(sim.p.motion[above] == kernels.AWAKE)
    assert sim.p.vz[above].min() < -0.01  # falling into the hole


def _draining(seed=5):
    rng = np.random.default_rng(seed)
    width, height = 0.4, 0.3
    xc, zc, rp = 0.2, 0.08, 0.05

    def in_pipe(x, z, r):
        return np.hypot(x - xc, z - zc) < rp + r + 1e-3

    x, z, r = lattice_fill(0.0, width, 0.0, height, 0.006, 0.009, rng, exclude=in_pipe)
    walls = Walls()
    walls.add_segment("bottom", 0.0, 0.0, width, 0.0)
    walls.add_segment("left", 0.0, 0.0, 0.0, height + 0.1)
    walls.add_segment("right", width, 0.0, width, height + 0.1)
    walls.add_pipe("pipe", xc, zc, rp, opening_width=0.045)
    sim = Simulation(Particles.create(x, z, r, RHO), walls, ContactModel())
    sim.set_sleep(ON)
    return sim


def test_sleep_is_bit_identical_for_one_and_two_threads():
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs two threads")
    out, before = [], numba.get_num_threads()
    for threads in (1, 2):
        numba.set_num_threads(threads)
        sim = _draining()
        sim.run(6000)
        out.append((sim.p.x.copy(), sim.p.vz.copy(), sim.p.motion.copy(), sim.hist.copy()))
    numba.set_num_threads(before)
    assert np.count_nonzero(out[0][2] == kernels.ASLEEP) > 0  # the test exercises sleep
    for a, b in zip(*out):
        assert np.array_equal(a, b)


def test_sleep_state_survives_a_checkpoint_bit_for_bit(tmp_path):
    whole = _draining()
    whole.run(6000)
    part = _draining()
    part.run(3000)
    assert np.count_nonzero(part.p.motion == kernels.ASLEEP) > 0
    part.save_checkpoint(tmp_path / "c.h5")
    resumed = Simulation.load_checkpoint(tmp_path / "c.h5")
    assert resumed.sleep == ON
    resumed.run(3000)
    for name in ("x", "z", "vx", "vz", "w", "motion", "calm", "fx_sleep"):
        assert np.array_equal(getattr(resumed.p, name), getattr(whole.p, name)), name
    assert np.array_equal(resumed.hist, whole.hist)
    assert np.array_equal(resumed.removed_log()["id"], whole.removed_log()["id"])


def _bed_under_a_changing_body_force(path, every_body_every_step):
    """The settled bed, sleep on, 5000 steps; at step 3000 an upward body force of half the
    weight appears in place (as the seepage coupling writes it) on the left half and the
    right wall starts to move away. ``every_body_every_step`` makes each step gather every
    body's forces and visit every row, the work the still-body shortcut skips."""
    sim = Simulation.load_checkpoint(path)
    sim.set_sleep(ON)
    sim.woken_on_the_left = 0
    for s in range(5000):
        if s == 3020:
            sim.woken_on_the_left = int(np.count_nonzero((sim.p.motion == kernels.AWAKE) & (sim.p.x < 0.1)))
        if s == 3000:
            left = sim.p.x < 0.1
            sim.p.ext_fz[left] = 0.5 * sim.p.m[left] * 9.81
            sim.set_wall_velocity("right", 0.05, 0.0)
        if every_body_every_step:
            sim._regather = True
        sim.run(1)
    return sim


def test_skipping_untouched_still_bodies_changes_nothing(settled_state):
    # The shortcut neither reads the contacts of a still body no awake body touches nor
    # visits its neighbour-list row; the run must equal one that reads every body every
    # step, bit for bit, also when an external force changes under sleepers.
    sims = [_bed_under_a_changing_body_force(settled_state, every) for every in (False, True)]
    asleep = sims[0].p.motion == kernels.ASLEEP
    assert np.count_nonzero(asleep) > 0.3 * sims[0].n_alive  # the shortcut had work to skip
    assert sims[0].woken_on_the_left > 10  # the body force woke sleepers
    for name in ("x", "z", "vx", "vz", "w", "fx", "fz", "tq", "motion", "calm", "fx_sleep"):
        assert np.array_equal(getattr(sims[0].p, name), getattr(sims[1].p, name)), name
    assert np.array_equal(sims[0].hist, sims[1].hist)
    assert np.array_equal(sims[0].out, sims[1].out)


def test_sleep_off_integrates_every_body():
    sim = _draining()
    sim.run(3000)
    assert sim.n_awake < sim.n_alive
    sim.set_sleep(SleepPolicy(enabled=False))
    assert sim.n_awake == sim.n_alive
    sim.run(10)
    assert sim.n_awake == sim.n_alive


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


def test_bad_sleep_settings_and_fixed_masks_are_refused():
    with pytest.raises(ConfigError, match="dem.sleep_force"):
        SleepPolicy(enabled=True, force=0.0)
    with pytest.raises(ConfigError, match="dem.sleep_dwell"):
        SleepPolicy(enabled=True, dwell=-1.0)
    with pytest.raises(ConfigError, match="particles.fixed"):
        Particles.create(np.zeros(3), np.zeros(3), np.ones(3), RHO, fixed=np.ones(2, bool))
    with pytest.raises(ConfigError, match="particles.vz"):
        Particles.create(np.zeros(2), np.zeros(2), np.ones(2), RHO, vz=np.ones(2), fixed=np.ones(2, bool))


@pytest.mark.parametrize("k", [1, 2, 3, 8])
@pytest.mark.parametrize("n_awake_end", [0, 1, 3000])
def test_thread_ranges_share_the_awake_bodies_equally(k, n_awake_end):
    # Awake bodies at one end of the index range plus a few scattered, as in a draining
    # bed; each thread's contiguous range must hold an equal share of them (within one).
    n = 10_000
    rng = np.random.default_rng(5)
    motion = np.full(n, kernels.ASLEEP, np.int8)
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
