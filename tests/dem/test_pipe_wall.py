"""A pipe wall of finite thickness at the opening: radial faces, a bore, one contact per corner."""
import math

import numpy as np
import pytest

from leakdem.dem import ContactModel, Particles, Simulation, Walls
from leakdem.errors import ConfigError

RHO = 2650.0
XC, ZC, RP = 0.5, 0.3, 0.2


def _scene(x, z, r, vx=None, vz=None):
    p = Particles.create(np.atleast_1d(x), np.atleast_1d(z), np.atleast_1d(r), RHO,
                         vx=None if vx is None else np.atleast_1d(vx), vz=None if vz is None else np.atleast_1d(vz))
    w = Walls()
    w.add_segment("bottom", 0.0, 0.0, 1.0, 0.0)
    w.add_pipe("pipe", XC, ZC, RP, opening_width=0.0)
    return Simulation(p, w, ContactModel(), local_damping=0.0)


def test_thick_wall_adds_faces_and_bore_and_moves_removal_to_the_bore():
    sim = _scene(XC, ZC + RP + 0.05, 0.01)
    W, t = 0.08, 0.03
    sim.set_pipe_opening("pipe", W, wall_thickness=t)
    half = math.asin(W / (2 * RP))
    for side, theta in (("left", 0.5 * math.pi + half), ("right", 0.5 * math.pi - half)):
        g = sim.wgeom[sim.walls.index(f"pipe_edge_{side}")]
        assert g[:4] == pytest.approx([XC + RP * math.cos(theta), ZC + RP * math.sin(theta),
                                       XC + (RP - t) * math.cos(theta), ZC + (RP - t) * math.sin(theta)], abs=1e-14)
    bore = sim.wgeom[sim.walls.index("pipe_bore")]
    assert bore[2] == pytest.approx(RP - t)
    assert bore[3:5] == pytest.approx(sim.wgeom[sim.walls.index("pipe")][3:5])
    assert tuple(sim.pipe) == pytest.approx((XC, ZC, RP - t))
    # Reopening updates the same walls instead of adding more.
    n = len(sim.walls.names)
    sim.set_pipe_opening("pipe", 0.06, wall_thickness=t)
    assert len(sim.walls.names) == n


def test_grain_falls_through_the_slot_and_is_removed_at_the_bore_not_at_the_outer_radius():
    # A disk narrower than the slot, dropped on the axis: it passes the outer radius and
    # is removed only once its centre is inside the bore.
    sim = _scene(XC, ZC + RP + 0.03, 0.01)
    t = 0.05
    sim.set_pipe_opening("pipe", 0.06, wall_thickness=t)
    for _ in range(400):
        sim.run(50)
        if not sim.p.alive.any():
            break
    log = sim.removed_log()
    assert log["id"].size == 1 and log["kind"][0] == 1
    rad = math.hypot(log["x"][0] - XC, log["z"][0] - ZC)
    assert RP - t - 0.01 < rad < RP - t  # removed on crossing the bore, one step of travel at most


def test_a_grain_on_a_corner_is_one_contact_and_carries_its_weight():
    # A disk resting on the left corner of a thick-walled opening touches the outer arc's
    # end point and the face's end point (the same point): it must be one contact.
    W, t, r = 0.1, 0.03, 0.015
    half = math.asin(W / (2 * RP))
    theta = 0.5 * math.pi + half
    cx, cz = XC + RP * math.cos(theta), ZC + RP * math.sin(theta)
    # Centre straight above the corner, overlapping it a little.
    sim = _scene(cx, cz + r - 1e-5, r)
    sim.set_pipe_opening("pipe", W, wall_thickness=t)
    sim.set_local_damping(0.7)
    sim.run(1)
    c = sim.contacts()
    assert c.wall_p.size == 1
    assert c.wall_id[0] == sim.walls.index("pipe_edge_left")
    # The same disk on the zero-thickness pipe: one contact, the arc's corner.
    sim0 = _scene(cx, cz + r - 1e-5, r)
    sim0.set_pipe_opening("pipe", W)
    sim0.run(1)
    c0 = sim0.contacts()
    assert c0.wall_p.size == 1 and c0.wall_id[0] == sim0.walls.index("pipe")
    # Same corner, same law: the same force on the disk.
    assert c.wall_fz[0] == pytest.approx(c0.wall_fz[0], rel=1e-12)


def test_thick_wall_survives_a_checkpoint(tmp_path):
    sim = _scene(XC, ZC + RP + 0.03, 0.01)
    sim.set_pipe_opening("pipe", 0.06, wall_thickness=0.04)
    sim.run(200)
    path = tmp_path / "c.h5"
    sim.save_checkpoint(path)
    back = Simulation.load_checkpoint(path)
    assert back.walls.names == sim.walls.names
    assert np.array_equal(back.wgeom, sim.wgeom) and np.array_equal(back.pipe, sim.pipe)
    sim.run(300)
    back.run(300)
    assert np.array_equal(back.p.z, sim.p.z)


def test_thickness_beyond_the_radius_is_refused():
    sim = _scene(XC, ZC + RP + 0.03, 0.01)
    with pytest.raises(ConfigError, match="pipe_wall_thickness"):
        sim.set_pipe_opening("pipe", 0.06, wall_thickness=RP)


def test_the_arcs_reach_prefilter_keeps_exactly_the_pairs_of_the_full_test():
    # within_reach rejects a point by its distance to the arc's whole circle before any
    # trigonometry; it must agree with the closest-point test everywhere, including at
    # the opening's corners and for open-ended arcs.
    import math

    from numba import njit

    from leakdem.dem.geometry import ARC, closest_point, within_reach

    @njit
    def both(kind, g, px, pz, cut):
        cx, cz = closest_point(kind, g, px, pz)
        return within_reach(kind, g, px, pz, cut), (px - cx) ** 2 + (pz - cz) ** 2 < cut * cut

    rng = np.random.default_rng(7)
    for open_ends in (0.0, 1.0):
        g = np.array([4.0, 1.0, 0.5, math.radians(100.0), math.radians(340.0), open_ends])
        ang = rng.uniform(0.0, 2.0 * math.pi, 20000)
        rad = 0.5 + rng.uniform(-0.05, 0.05, ang.size)
        cut = rng.uniform(0.001, 0.03, ang.size)
        hits = 0
        for a, d, c in zip(ang, rad, cut):
            fast, full = both(ARC, g, 4.0 + d * math.cos(a), 1.0 + d * math.sin(a), c)
            assert fast == full
            hits += full
        assert 0 < hits < ang.size  # both outcomes were exercised
