"""Where the defects of the pipe are: plain geometry shared by the engine, the fluid mesh,
the measurements and the report.

A defect is an opening of chord ``width`` (m) centred at ``angle`` (deg) on the pipe,
measured from the crown, positive towards +x (clockwise in the usual x-right, z-up
picture): 0 crown, 45 right shoulder, 90 right springline, 180 (or -180) invert, -45 left
shoulder. In the engine's convention (radians counter-clockwise from +x) its centre is at
``pi/2 - radians(angle)``.
"""
from __future__ import annotations

import math

__all__ = ["ANGLE_LIMIT", "centre_theta", "half_angle", "direction", "mouth", "solid_arcs", "chord_ends",
           "is_crown", "above_defect_mask", "defect_axis", "above_opening_applies", "figure11_window"]

ANGLE_LIMIT = 180.0  # |angle| <= 180 deg; +180 and -180 are both the invert
TWO_PI = 2.0 * math.pi


def centre_theta(angle_deg: float) -> float:
    """The defect's centre in radians counter-clockwise from +x. Exactly pi/2 at the crown
    (angle 0), so a crown opening gives the same wall rows as before angles existed."""
    return 0.5 * math.pi - math.radians(angle_deg)


def half_angle(width: float, radius: float) -> float:
    """Half the angle (rad) that a chord of ``width`` subtends on a circle of ``radius``."""
    return math.asin(width / (2.0 * radius))


def direction(angle_deg: float) -> tuple[float, float]:
    """Unit vector from the pipe centre through the defect's centre: (0, 1) at the crown,
    (1, 0) at the right springline."""
    a = math.radians(angle_deg)
    return math.sin(a), math.cos(a)


def mouth(xc: float, zc: float, radius: float, angle_deg: float) -> tuple[float, float]:
    """The point of the pipe's outer circle at the defect's centre (m)."""
    ux, uz = direction(angle_deg)
    return xc + radius * ux, zc + radius * uz


def chord_ends(xc, zc, radius, width, angle_deg):
    """The opening's two end points ``((x_ccw, z_ccw), (x_cw, z_cw))`` (m): the
    counter-clockwise end first (the left end at the crown)."""
    phi, half = centre_theta(angle_deg), half_angle(width, radius)
    return ((xc + radius * math.cos(phi + half), zc + radius * math.sin(phi + half)),
            (xc + radius * math.cos(phi - half), zc + radius * math.sin(phi - half)))


def is_crown(angle_deg: float, tol_deg: float = 1e-9) -> bool:
    return abs(float(angle_deg)) <= tol_deg


def solid_arcs(openings, radius: float) -> list[tuple[float, float]]:
    """The pipe's solid wall between the openings, as arcs ``(theta0, span)`` (rad,
    counter-clockwise).

    ``openings`` is a sequence of ``(width, angle_deg)``; arc ``k`` starts at the
    counter-clockwise end of opening ``k`` (in the given order for the first, then around
    the circle counter-clockwise) and ends at the clockwise end of the next opening. One
    opening gives one arc, ``(centre + half, 2 pi - 2 half)``. Raises ``ValueError`` when
    two openings overlap or touch (no wall would be left between them)."""
    ops = [(float(w), float(a)) for w, a in openings]
    if not ops:
        raise ValueError("at least one opening is needed")
    for w, _ in ops:
        if not 0.0 <= w < 2.0 * radius:
            raise ValueError(f"an opening width in [0, {2.0 * radius}) m is needed; got {w}")
    # Order counter-clockwise from the first opening.
    phi0 = centre_theta(ops[0][1])
    order = sorted(range(len(ops)), key=lambda i: (centre_theta(ops[i][1]) - phi0) % TWO_PI)
    arcs = []
    for k, i in enumerate(order):
        j = order[(k + 1) % len(order)]
        phi_i, half_i = centre_theta(ops[i][1]), half_angle(ops[i][0], radius)
        phi_j, half_j = centre_theta(ops[j][1]), half_angle(ops[j][0], radius)
        start = phi_i + half_i
        if len(ops) == 1:
            span = TWO_PI - 2.0 * half_i
        else:
            span = ((phi_j - half_j) - start) % TWO_PI
            gap = (phi_j - phi_i) % TWO_PI
            if gap <= half_i + half_j or span <= 0.0:
                raise ValueError(f"openings at {ops[i][1]:g} and {ops[j][1]:g} deg overlap: their "
                                 f"centres are {math.degrees(gap):.3g} deg apart, their half angles add to "
                                 f"{math.degrees(half_i + half_j):.3g} deg")
        arcs.append((start % TWO_PI, span))
    return arcs


def above_defect_mask(x, z, xc, zc, radius, angle_deg, half_width):
    """Where a point is "above the defect": the column ``|x - x_axis| <= half_width`` (m)
    above ``z_axis`` (``defect_axis``: the mouth of an opening on the upper half of the
    pipe), outside the pipe. At the crown the column over the crown; at a 45 deg shoulder
    the column over the shoulder's mouth. ``x``, ``z`` broadcast (numpy)."""
    import numpy as np
    xa, za = defect_axis(xc, zc, radius, angle_deg)
    x, z = np.asarray(x, float), np.asarray(z, float)
    outside = (x - xc) ** 2 + (z - zc) ** 2 > radius ** 2
    return (np.abs(x - xa) <= half_width) & (z >= za) & outside

def defect_axis(xc: float, zc: float, radius: float, angle_deg: float) -> tuple[float, float]:
    """``(x, z)`` where the ground above a defect is measured from: the defect's mouth
    when it is on the upper half of the pipe (``|angle| <= 90`` deg: the sand above it runs
    down into it, so the pit and its shoulders form about the vertical through the
    mouth), else the crown (an opening facing down drains the ground round the pipe; what
    lies above it is the pipe). At the crown both are ``(xc, zc + radius)`` exactly."""
    if abs(float(angle_deg)) <= 90.0:
        return mouth(xc, zc, radius, angle_deg)
    return xc, zc + radius


def above_opening_applies(angle_deg: float) -> bool:
    """Whether soil lies straight above the opening (``|angle| < 90`` deg): the claims about
    the stress above the defect (paper C4) need it."""
    return abs(float(angle_deg)) < 90.0


def figure11_window(width, height, xc, zc, diameter) -> tuple[float, float, float, float]:
    """``(x0, x1, z0, z1)`` (m) of the paper's Figure 11 window about the pipe: 2.5 pipe
    diameters either side of its axis, from its invert up 3 diameters, clipped to the box
    (the paper's x 1.5-6.5 m, z 0.5-3.5 m for its 1 m pipe at (4, 1) in an 8 x 4 m box)."""
    return (max(0.0, xc - 2.5 * diameter), min(width, xc + 2.5 * diameter),
            max(0.0, zc - 0.5 * diameter), min(height, zc - 0.5 * diameter + 3.0 * diameter))
