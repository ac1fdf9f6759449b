"""A disk sliding down a rough incline: acceleration ``g (sin theta - mu cos theta)``.

Coulomb sliding holds while the contact slips; a disk (I = m R^2 / 2) slips on an
incline when ``tan theta > 3 mu``, so theta = 35 deg with mu = 0.2 (tan 0.70 > 0.60).
The contact's shear dashpot is off while it slides (``dashpot_mode: slip_off``): in PFC's
default ``full`` mode it adds ``c_s v_slip`` to the Coulomb limit, and the disk of this
scene then rolls (at ``(2/3)(g sin - mu_r g cos)``, the rolling-resistance limit) instead
of sliding, which is that mode's law, not Coulomb's. The rolling resistance holds the
spin, and it does not enter the sliding acceleration.
The disk radii are R0, 2 R0 and 4 R0: the law does not depend on size. The band, 0.5 %:
the acceleration is measured from the velocity change over a window after the normal
contact's oscillation has died out (beta 0.2 damps it within a few periods), so what is
left is round-off and the residual oscillation.
"""
from __future__ import annotations

import math

import numpy as np

from ..dem import ContactModel, Particles, Simulation, Walls
from ._common import G, RHO, figure, save
from .table import Row, within

THETA = math.radians(35.0)
MU = 0.2
R0 = 0.005
RATIOS = (1.0, 2.0, 4.0)


def slide(radius, model, t_settle=0.05, t_window=0.2):
    """Return (acceleration along the slope, times, speeds) of a disk on the incline."""
    c, s = math.cos(THETA), math.sin(THETA)
    walls = Walls()
    L = 5.0
    walls.add_segment("incline", 0.0, 0.0, L * c, -L * s)
    p0 = Particles.create([0.0], [0.0], [radius], RHO)
    ov = model.wall_overlap(radius, float(p0.m[0]) * G * c)
    d = radius - ov
    # Start at rest, a little down the slope, at the equilibrium overlap.
    x0, z0 = 0.1 * c + d * s, -0.1 * s + d * c
    p = Particles.create([x0], [z0], [radius], RHO)
    sim = Simulation(p, walls, model, timestep_safety=0.2, domain=(-1.0, 6.0, -4.0, 1.0))
    ts, vs = [], []

    def rec(sm):
        ts.append(sm.time)
        vs.append(sm.p.vx[0] * c - sm.p.vz[0] * s)

    n = int((t_settle + t_window) / sim.dt)
    sim.run(n, observers=[(10, rec)])
    ts, vs = np.array(ts), np.array(vs)
    win = ts >= t_settle
    a = np.polyfit(ts[win], vs[win], 1)[0]
    return float(a), ts, vs


def run(quick, out_dir, seed):
    model = ContactModel(e_star=5e7, friction=MU, rolling_friction=0.3, dashpot_mode="slip_off")
    a_ref = G * (math.sin(THETA) - MU * math.cos(THETA))
    rows = []
    fig, ax = figure(figsize=(4.5, 3.2))
    for ratio in RATIOS:
        a, ts, vs = slide(ratio * R0, model)
        ax.plot(ts, vs, label=f"R = {ratio:g} R0: a = {a:.4f}")
        rows.append(Row("incline", f"sliding acceleration, R = {ratio:g} R0", a, f"{a_ref:.4f}", "0.5 %",
                        "m/s2", within(a, a_ref, 0.005),
                        "Coulomb sliding: g (sin 35 - 0.2 cos 35) deg, slipping as tan > 3 mu; "
                        "band: residual normal oscillation"))
    tt = np.linspace(0, ts[-1], 10)
    ax.plot(tt, a_ref * tt, "k--", lw=1, label=f"g(sin - mu cos) = {a_ref:.4f}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("speed along slope (m/s)")
    ax.legend(fontsize=7)
    save(fig, out_dir / "incline.png")
    return rows
