"""Wall geometry kernels: the closest point of a wall to a disk centre.

Walls are stored as rows of a ``(n_walls, 6)`` float array with an integer kind:

* ``SEGMENT``: ``x0, z0, x1, z1`` (m) - a straight segment, contact on either side and at
  its end points.
* ``ARC``: ``xc, zc, R, theta0, span`` (m, m, m, rad, rad) - the part of a circle from
  ``theta0`` counter-clockwise over ``span``. A full circle has ``span = 2 pi``; a pipe
  with an opening at its crown is an arc whose two end points are rigid corners. A sixth
  entry ``open_ends`` = 1 gives the end points to the walls that meet the arc there (the
  radial faces of a pipe wall of finite thickness), so no corner is counted twice.

A wall switched off during a run (``Simulation.set_wall_active``) keeps its row and its
index, its kind shifted by ``INACTIVE``: its closest point is infinitely far, so it
exerts no force and no particle-wall pair is listed for it.
"""
from __future__ import annotations

import math

import numba as nb

SEGMENT = 0
ARC = 1
TWO_PI = 2.0 * math.pi
INACTIVE = 8  # kind offset of a switched-off wall (SEGMENT + INACTIVE, ARC + INACTIVE)


@nb.njit(inline="always", cache=True)
def closest_point(kind, g, px, pz):
    """Closest point ``(cx, cz)`` of wall geometry row ``g`` to the point ``(px, pz)``."""
    if kind >= INACTIVE:
        return px + 1e30, pz  # switched off: never within reach of a disk
    if kind == SEGMENT:
        ex = g[2] - g[0]
        ez = g[3] - g[1]
        len2 = ex * ex + ez * ez
        s = 0.0
        if len2 > 0.0:
            s = ((px - g[0]) * ex + (pz - g[1]) * ez) / len2
            s = min(1.0, max(0.0, s))
        return g[0] + s * ex, g[1] + s * ez
    xc = g[0]
    zc = g[1]
    rad = g[2]
    phi = math.atan2(pz - zc, px - xc)
    rel = (phi - g[3]) % TWO_PI
    if rel <= g[4]:
        return xc + rad * math.cos(phi), zc + rad * math.sin(phi)
    if g[5] != 0.0:
        # Open-ended arc: its end points belong to the walls that meet it there (the
        # faces of a thick pipe wall), so a corner is one contact, not two.
        return px + 1e30, pz
    # Outside the solid arc: the nearer end point (a rigid corner of the opening).
    a0 = g[3]
    a1 = g[3] + g[4]
    x0 = xc + rad * math.cos(a0)
    z0 = zc + rad * math.sin(a0)
    x1 = xc + rad * math.cos(a1)
    z1 = zc + rad * math.sin(a1)
    d0 = (px - x0) ** 2 + (pz - z0) ** 2
    d1 = (px - x1) ** 2 + (pz - z1) ** 2
    if d0 <= d1:
        return x0, z0
    return x1, z1


@nb.njit(inline="always", cache=True)
def within_reach(kind, g, px, pz, cut):
    """Whether wall row ``g`` comes closer than ``cut`` to the point ``(px, pz)``. An arc
    is first tested against its whole circle (every point of the circle lies at least
    ``|d - R|`` from the point), which spares the trigonometry for almost every disk."""
    if kind == ARC:
        d = math.sqrt((px - g[0]) ** 2 + (pz - g[1]) ** 2)
        if abs(d - g[2]) > cut * (1.0 + 1e-9):  # margin: never drops a pair the full test keeps
            return False
    cx, cz = closest_point(kind, g, px, pz)
    return (px - cx) ** 2 + (pz - cz) ** 2 < cut * cut
