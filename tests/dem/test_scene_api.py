"""Changing a running scene: walls switched off and on, walls moved on a schedule,
particles added and poured, with every other contact history kept."""
import numpy as np
import pytest

from leakdem.dem import ContactModel, Particles, Simulation, Walls
from leakdem.dem.packing import lattice_fill
from leakdem.dem.scene import Pourer, WallSchedule
from leakdem.errors import ConfigError

G = 9.81
RHO = 1800.0


def _pair_hist(sim):
    a = np.repeat(np.arange(len(sim.p)), np.diff(sim.nb_start))
    return {(int(sim.p.ids[i]), int(sim.p.ids[j])): tuple(h)
            for i, j, h in zip(a, sim.nb_j, sim.hist) if h.any()}


def _wall_hist(sim):
    return {(int(sim.p.ids[p]), int(w)): tuple(h)
            for p, w, h in zip(sim.ws_p, sim.ws_wall, sim.ws_hist) if h.any()}


@pytest.fixture(scope="module")
def settled():
    """A small settled box on a sloping floor (so the floor contacts carry shear history)."""
    rng = np.random.default_rng(5)
    x, z, r = lattice_fill(0.0, 0.2, 0.03, 0.2, 0.004, 0.005, rng)
    w = Walls()
    w.add_segment("floor", 0.0, 0.0, 0.2, 0.02)
    w.add_segment("left", 0.0, 0.0, 0.0, 0.5)
    w.add_segment("right", 0.2, 0.0, 0.2, 0.5)
    w.add_segment("catch", -0.3, -0.3, 0.5, -0.3)
    sim = Simulation(Particles.create(x, z, r, RHO), w, ContactModel(e_star=1e6), local_damping=0.7)
    sim.run(3000)
    return sim


def _copy(sim):
    import copy
    return copy.deepcopy(sim)


def test_switching_a_wall_off_keeps_every_other_history(settled):
    sim = _copy(settled)
    h0, w0 = _pair_hist(sim), _wall_hist(sim)
    floor = sim.walls.index("floor")
    assert any(k[1] == floor for k in w0)  # the floor carries shear history to drop
    sim.set_wall_active("floor", False)
    assert not sim.wall_active("floor")
    assert _pair_hist(sim) == h0
    assert _wall_hist(sim) == {k: v for k, v in w0.items() if k[1] != floor}
    assert not np.any(sim.ws_wall == floor)
    sim.run(200)
    assert np.all(sim.wall_force("floor") == 0.0)


def test_without_walls_the_bed_falls_freely(settled):
    # Contact forces cancel in pairs, so the centre of mass follows the leapfrog free
    # fall z(n dt) = z0 + v(-dt/2) n dt - g dt^2 n (n + 1) / 2 to round-off.
    sim = _copy(settled)
    sim.set_local_damping(0.0)
    for name in ("floor", "left", "right"):
        sim.set_wall_active(name, False)
    m = sim.p.m
    zc0 = np.sum(m * sim.p.z) / m.sum()
    vc0 = np.sum(m * sim.p.vz) / m.sum()
    n = 400
    sim.run(n)
    zc = np.sum(sim.p.m * sim.p.z) / sim.p.m.sum()
    expect = zc0 + vc0 * n * sim.dt - 0.5 * G * sim.dt ** 2 * n * (n + 1)
    assert zc == pytest.approx(expect, abs=1e-9)
    assert zc0 - zc > 0.005  # it really fell


def test_a_wall_switched_back_on_carries_again(settled):
    sim = _copy(settled)
    sim.set_wall_active("floor", False)
    sim.set_wall_active("floor", True)
    assert sim.wall_active("floor")
    sim.run(300)
    weight = sim.p.m[sim.p.alive].sum() * G
    # The floor and the two side walls carry the bed again (statics within 2 %).
    fz = sum(sim.wall_force(n)[1] for n in ("floor", "left", "right"))
    assert -fz == pytest.approx(weight, rel=0.02)


def test_inactive_wall_checkpoint_round_trip(settled, tmp_path):
    sim = _copy(settled)
    sim.set_wall_active("left", False)
    sim.save_checkpoint(tmp_path / "c.h5")
    back = Simulation.load_checkpoint(tmp_path / "c.h5")
    assert not back.wall_active("left") and back.next_id == sim.next_id
    sim.run(100)
    back.run(100)
    assert np.array_equal(sim.p.x, back.p.x) and np.array_equal(sim.p.z, back.p.z)


def test_wall_activity_bad_input(settled):
    sim = _copy(settled)
    with pytest.raises(ConfigError, match="walls.floor.active"):
        sim.set_wall_active("floor", "off")
    with pytest.raises(ConfigError, match="nope"):
        sim.set_wall_active("nope", False)
    sim.set_wall_velocity("right", 0.01, 0.0)
    with pytest.raises(ConfigError, match="walls.right.active.*at rest"):
        sim.set_wall_active("right", False)
    sim.set_wall_active("left", False)
    with pytest.raises(ConfigError, match="walls.left.*active wall for set_wall_velocity"):
        sim.set_wall_velocity("left", 0.0, 0.1)


def test_schedule_moves_a_wall_over_its_window(settled):
    sim = _copy(settled)
    v = -0.02
    t0 = sim.time + 0.01
    sched = WallSchedule(WallSchedule.move("catch", (0.0, v), t0, t0 + 0.05)
                         + [(t0 + 0.06, ("deactivate", "catch"))], every=10)
    z_before = sim.wgeom[sim.walls.index("catch"), 1]
    sim.run(int(0.08 / sim.dt), observers=[sched.observer(sim)])
    assert sched.done and [a[2][0] for a in sched.log] == ["velocity", "velocity", "deactivate"]
    for (t_plan, _), (t_done, _, _) in zip(sched.actions, sched.log):
        assert 0.0 <= t_done - t_plan <= 10 * sim.dt + 1e-12  # within one observer interval
    moved = sim.wgeom[sim.walls.index("catch"), 1] - z_before
    ran = sched.log[1][0] - sched.log[0][0]
    assert moved == pytest.approx(v * ran, rel=1e-9)
    assert not sim.wall_active("catch")


def test_schedule_bad_input(settled):
    for bad, key in (([(-1.0, ("activate", "floor"))], "schedule\\[0\\].time"),
                     ([(0.0, ("explode", "floor"))], "schedule\\[0\\].action"),
                     ([(0.0, ("velocity", "floor", 1.0))], "schedule\\[0\\].action"),
                     ([0.5], "schedule\\[0\\]")):
        with pytest.raises(ConfigError, match=key):
            WallSchedule(bad)
    with pytest.raises(ConfigError, match="schedule.every"):
        WallSchedule([], every=0)
    with pytest.raises(ConfigError, match="nope"):
        WallSchedule([(0.0, ("deactivate", "nope"))]).observer(settled)


def test_add_particles_grows_every_field_and_keeps_histories(settled):
    sim = _copy(settled)
    sim.set_local_damping(0.0)
    h0, w0 = _pair_hist(sim), _wall_hist(sim)
    n0 = len(sim.p)
    ids = sim.add_particles([0.05, 0.15], [0.4, 0.42], [0.005, 0.0045], RHO, vz=[0.0, -0.5])
    assert ids.tolist() == [n0, n0 + 1] and len(set(sim.p.ids.tolist())) == n0 + 2
    for name in Particles.FIELDS:
        assert getattr(sim.p, name).shape[0] == n0 + 2, name
    assert _pair_hist(sim) == h0 and _wall_hist(sim) == w0
    # A new disk falls freely until it meets the bed: leapfrog from v(-dt/2).
    k = int(np.nonzero(sim.p.ids == ids[1])[0][0])
    z0, v0 = sim.p.z[k], sim.p.vz[k]
    n = 50
    sim.run(n)
    k = int(np.nonzero(sim.p.ids == ids[1])[0][0])
    assert sim.p.z[k] == pytest.approx(z0 + v0 * n * sim.dt - 0.5 * G * sim.dt ** 2 * n * (n + 1), rel=1e-12)
    # ids stay new after removals: above every id alive or logged.
    more = sim.add_particles([0.1], [0.45], [0.005], RHO)
    assert more[0] == n0 + 2


def test_an_added_fixed_disk_stays_put(settled):
    sim = _copy(settled)
    (pid,) = sim.add_particles([0.1], [0.45], [0.005], RHO, fixed=[True])
    sim.run(100)
    k = int(np.nonzero(sim.p.ids == pid)[0][0])
    assert (sim.p.x[k], sim.p.z[k]) == (0.1, 0.45)


def test_add_particles_bad_input(settled):
    sim = _copy(settled)
    lo, hi = sim.domain[2], sim.domain[3]
    with pytest.raises(ConfigError, match="add_particles.z"):
        sim.add_particles([0.1], [hi + 1.0], [0.005], RHO)
    with pytest.raises(ConfigError, match="add_particles.x"):
        sim.add_particles([np.nan], [0.4], [0.005], RHO)
    with pytest.raises(ConfigError, match="add_particles.r.*critical step"):
        sim.add_particles([0.1], [0.4], [0.0001], RHO)
    with pytest.raises(ConfigError, match="particles.density"):
        sim.add_particles([0.1], [0.4], [0.005], -1.0)
    assert lo < hi


def test_pourer_rate_no_overlap_and_seeded(settled):
    def pour(seed):
        sim = _copy(settled)
        pr = Pourer((0.02, 0.18, 0.3, 0.45), rate=400.0, radius_range=(0.004, 0.005), density=RHO,
                    seed=seed, total=30, every=20)
        gaps = []

        def check(s):  # right after each insertion, no new disk overlaps anything
            p = s.p
            a = p.alive
            d = np.hypot(p.x[a][:, None] - p.x[a][None, :], p.z[a][:, None] - p.z[a][None, :])
            rr = p.r[a][:, None] + p.r[a][None, :]
            new = p.ids[a] >= settled.next_id
            np.fill_diagonal(d, np.inf)
            gaps.append(float((d - rr)[new].min()) if new.any() else np.inf)

        t_end = 0.06
        sim.run(int(t_end / sim.dt), observers=[pr.observer(sim), (20, check)])
        return sim, pr, gaps, t_end

    sim, pr, gaps, t_end = pour(7)
    # 400 disks/s for 0.06 s would be 24; floor(rate t) at the last call (within 20 steps).
    # floor(rate t) at the last call, t within one interval (20 steps) of the run's end.
    assert pr.deferred == 0
    assert int(400.0 * (t_end - 20 * sim.dt)) <= pr.inserted <= int(400.0 * t_end)
    assert min(gaps[:3]) > -1e-3 * 0.004  # placed apart; later the pour is in contact
    again, pr2, _, _ = pour(7)
    new = sim.p.ids >= settled.next_id
    new2 = again.p.ids >= settled.next_id
    assert np.array_equal(np.sort(sim.p.r[new]), np.sort(again.p.r[new2]))
    other, _, _, _ = pour(8)
    assert not np.array_equal(np.sort(sim.p.r[new]), np.sort(other.p.r[other.p.ids >= settled.next_id]))
    assert pr.settings()["seed"] == 7


def test_pourer_bad_input(settled):
    ok = dict(region=(0.02, 0.18, 0.3, 0.45), rate=100.0, radius_range=(0.004, 0.005), density=RHO, seed=1)
    for key, value in (("region", (0.0, 0.005, 0.0, 1.0)), ("rate", 0.0), ("radius_range", (0.005, 0.004)),
                       ("density", 0.0), ("seed", 1.5), ("total", -1), ("every", 0)):
        with pytest.raises(ConfigError, match=f"pourer.{key}"):
            Pourer(**{**ok, key: value})
    with pytest.raises(ConfigError, match="pourer.region.*inside the domain"):
        Pourer(**{**ok, "region": (0.02, 0.18, 5.0, 6.0)}).observer(settled)
    with pytest.raises(ConfigError, match="pourer.radius_range.*critical step"):
        Pourer(**{**ok, "radius_range": (0.0001, 0.005)}).observer(settled)
