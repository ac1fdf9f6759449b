"""Openings anywhere on the pipe: end points at the angle, removal only through a gap,
two openings two gaps, and the crown opening exactly as before angles existed."""
import math

import numpy as np
import pytest

from leakdem import defects
from leakdem.dem import ContactModel, Particles, Simulation, Walls
from leakdem.dem import geometry
from leakdem.errors import ConfigError

RHO = 2650.0
XC, ZC, RP = 0.5, 0.5, 0.2


def _scene(x, z, r, vx=None, vz=None, gravity=(0.0, 0.0), opening=0.0):
    p = Particles.create(np.atleast_1d(x), np.atleast_1d(z), np.atleast_1d(r), RHO,
                         vx=None if vx is None else np.atleast_1d(vx), vz=None if vz is None else np.atleast_1d(vz))
    w = Walls()
    w.add_segment("bottom", 0.0, 0.0, 1.0, 0.0)
    w.add_pipe("pipe", XC, ZC, RP, opening_width=opening)
    return Simulation(p, w, ContactModel(), local_damping=0.0, gravity=gravity)


def _arc_ends(g):
    t0, t1 = g[3], g[3] + g[4]
    return ((g[0] + g[2] * math.cos(t0), g[1] + g[2] * math.sin(t0)),
            (g[0] + g[2] * math.cos(t1), g[1] + g[2] * math.sin(t1)))


@pytest.mark.parametrize("angle", [45.0, 90.0, 180.0, -45.0, 135.0])
def test_opening_end_points_lie_at_the_angle(angle):
    # Analytic: the two ends are a chord W apart, and their midpoint lies on the ray from
    # the centre at `angle` clockwise from the crown, sqrt(R^2 - W^2/4) from the centre.
    W, t = 0.1, 0.03
    sim = _scene(0.05, 0.05, 0.01)
    sim.set_pipe_opening("pipe", W, wall_thickness=t, angle=angle)
    (xa, za), (xb, zb) = _arc_ends(sim.wgeom[sim.walls.index("pipe")])
    assert math.hypot(xa - xb, za - zb) == pytest.approx(W, abs=1e-12)
    a = math.radians(angle)
    d = math.sqrt(RP ** 2 - W ** 2 / 4)
    assert ((xa + xb) / 2, (za + zb) / 2) == pytest.approx((XC + d * math.sin(a), ZC + d * math.cos(a)), abs=1e-12)
    # The solid arc is everything but the opening.
    assert sim.wgeom[sim.walls.index("pipe")][4] == pytest.approx(2 * math.pi - 2 * math.asin(W / (2 * RP)))
    # The wall's radial faces run from the arc's ends inwards along the radius, depth t.
    ends = {(round(xa, 12), round(za, 12)), (round(xb, 12), round(zb, 12))}
    for side in ("left", "right"):
        g = sim.wgeom[sim.walls.index(f"pipe_edge_{side}")]
        assert (round(g[0], 12), round(g[1], 12)) in ends
        assert math.hypot(g[2] - XC, g[3] - ZC) == pytest.approx(RP - t, abs=1e-12)
        cross = (g[0] - XC) * (g[3] - ZC) - (g[1] - ZC) * (g[2] - XC)
        assert cross == pytest.approx(0.0, abs=1e-12)  # radial


def _fire(angle_deg, opening_angle, W=0.1, r=0.012, speed=0.5, t=0.0):
    """A grain just outside the pipe on the ray at ``angle_deg``, moving at the centre."""
    ux, uz = defects.direction(angle_deg)
    x0, z0 = XC + (RP + 2 * r) * ux, ZC + (RP + 2 * r) * uz
    sim = _scene(x0, z0, r, vx=-speed * ux, vz=-speed * uz)
    sim.set_pipe_opening("pipe", W, wall_thickness=t, angle=opening_angle)
    sim.run(4000)
    return sim


@pytest.mark.parametrize("t", [0.0, 0.03])
def test_grain_is_removed_only_through_a_shoulder_opening(t):
    # Fired at the shoulder opening (45 deg): it enters and is removed as eroded.
    sim = _fire(45.0, 45.0, t=t)
    log = sim.removed_log()
    assert log["id"].size == 1 and log["kind"][0] == 1
    # Fired at the crown or at the other shoulder, where the wall is now solid: it bounces.
    for at in (0.0, -45.0):
        sim = _fire(at, 45.0, t=t)
        assert sim.removed_log()["id"].size == 0 and sim.p.alive.all()
        ux, uz = defects.direction(at)
        assert (sim.p.vx[0] * ux + sim.p.vz[0] * uz) > 0.0  # moving away from the pipe


def test_two_openings_give_two_gaps_and_each_erodes():
    W1, W2 = 0.1, 0.08
    sim = _scene(0.05, 0.05, 0.01)
    sim.set_pipe_openings("pipe", [(W1, 0.0), (W2, 180.0)], wall_thickness=0.02)
    arcs = [sim.wgeom[sim.walls.index(n)] for n in ("pipe", "pipe_arc1")]
    h1, h2 = math.asin(W1 / (2 * RP)), math.asin(W2 / (2 * RP))
    # crown's counter-clockwise end to the invert's clockwise end, and round to the crown
    assert arcs[0][3] == pytest.approx(0.5 * math.pi + h1) and arcs[0][4] == pytest.approx(math.pi - h1 - h2)
    assert arcs[1][3] == pytest.approx(1.5 * math.pi + h2) and arcs[1][4] == pytest.approx(math.pi - h1 - h2)
    for name in ("pipe_edge_left", "pipe_edge_right", "pipe_edge1_left", "pipe_edge1_right", "pipe_bore",
                 "pipe_bore1"):
        assert name in sim.walls.names
    # A point at a gap's centre is in no arc; at the springlines both sides are wall.
    for arc_ok, theta in ((False, 0.5 * math.pi), (False, 1.5 * math.pi), (True, 0.0), (True, math.pi)):
        inside = [((theta - g[3]) % (2 * math.pi)) <= g[4] for g in arcs]
        assert any(inside) == arc_ok
    # Each gap lets a grain through (the invert one: fired upwards from below).
    for at in (0.0, 180.0):
        ux, uz = defects.direction(at)
        s = _scene(XC + (RP + 0.03) * ux, ZC + (RP + 0.03) * uz, 0.012, vx=-0.5 * ux, vz=-0.5 * uz)
        s.set_pipe_openings("pipe", [(W1, 0.0), (W2, 180.0)])
        s.run(4000)
        assert s.removed_log()["kind"].tolist() == [1]
    # Back to one opening: the second arc and its walls become inert, indices kept.
    names = list(sim.walls.names)
    sim.set_pipe_openings("pipe", [(W1, 0.0)], wall_thickness=0.02)
    assert sim.walls.names == names
    g = sim.wgeom[sim.walls.index("pipe_arc1")]
    assert g[4] < 0 and g[5] == 1.0
    assert sim.wkind[sim.walls.index("pipe_edge1_left")] == geometry.ARC


def test_overlapping_openings_and_bad_angles_are_refused():
    sim = _scene(0.05, 0.05, 0.01)
    with pytest.raises(ConfigError, match="openings"):
        sim.set_pipe_openings("pipe", [(0.1, 0.0), (0.1, 10.0)])
    with pytest.raises(ConfigError, match="opening_angle"):
        sim.set_pipe_opening("pipe", 0.1, angle=200.0)


def _pile(opening_kw, n=40, seed=3):
    rng = np.random.default_rng(seed)
    x = XC + rng.uniform(-0.08, 0.08, n)
    z = ZC + RP + 0.03 + np.arange(n) * 0.022
    p = Particles.create(x, z, rng.uniform(0.008, 0.011, n), RHO)
    w = Walls()
    w.add_segment("bottom", 0.0, 0.0, 1.0, 0.0)
    w.add_pipe("pipe", XC, ZC, RP, **opening_kw)
    return Simulation(p, w, ContactModel(), local_damping=0.0, dt=2e-5)


@pytest.mark.parametrize("t", [0.0, 0.02])
def test_crown_opening_is_bit_identical_to_the_crown_only_geometry(t):
    # Reference: the walls a crown opening of width W had before openings had angles
    # (Walls.add_pipe's crown arc; for t > 0 the faces and bore appended in the order
    # edge_left, edge_right, bore), built here by hand.
    W = 0.09
    half = math.asin(W / (2 * RP))
    ref = _pile({"opening_width": W if t == 0 else 0.0})
    if t > 0:
        iw = ref.walls.index("pipe")
        ref.wgeom[iw, 3], ref.wgeom[iw, 4], ref.wgeom[iw, 5] = 0.5 * math.pi + half, 2 * math.pi - 2 * half, 1.0
        ref.walls.geom[iw] = ref.wgeom[iw].tolist()
        inner = RP - t
        for side, th in (("left", 0.5 * math.pi + half), ("right", 0.5 * math.pi - half)):
            c, s = math.cos(th), math.sin(th)
            ref._append_wall(f"pipe_edge_{side}", geometry.SEGMENT, (XC + RP * c, ZC + RP * s, XC + inner * c,
                                                                     ZC + inner * s), ref.wmu[iw], ref.wmur[iw])
        ref._append_wall("pipe_bore", geometry.ARC, (XC, ZC, inner, 0.5 * math.pi + half, 2 * math.pi - 2 * half,
                                                     1.0), ref.wmu[iw], ref.wmur[iw])
        ref.pipe = np.array([XC, ZC, inner])
        ref.rebuild()
    new = _pile({"opening_width": 0.0})
    new.set_pipe_opening("pipe", W, wall_thickness=t)  # angle 0: the crown
    assert new.walls.names == ref.walls.names
    assert np.array_equal(new.wkind, ref.wkind) and np.array_equal(new.wgeom, ref.wgeom)
    assert np.array_equal(new.pipe, ref.pipe)
    ref.run(15000)
    new.run(15000)
    assert np.array_equal(new.p.x, ref.p.x) and np.array_equal(new.p.z, ref.p.z)
    assert new.removed_log()["id"].tolist() == ref.removed_log()["id"].tolist()
    assert ref.removed_log()["id"].size > 0  # the pile did drain through the opening
