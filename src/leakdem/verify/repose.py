"""Angle of repose of a poured heap against rolling resistance.

Disks (d = 1 cm, radii within +-10 %, mu = 0.5) are poured with the seeded ``Pourer``
from a narrow region above the middle of a rough floor - a row of touching fixed disks
of the same size, built as full-circle walls - and left to come to rest; grains that
roll off the floor's ends leave the domain. The angle is the mean of the two flanks'
slopes, each a straight-line fit of the heap's top surface between 20 % and 80 % of its
height (the apex and the toe are left out). Three rolling-resistance coefficients
mu_r = 0, 0.1, 0.3 (quick: 0 and 0.3, smaller heaps).

References (the measured trend and literature ranges, not a law):
- the angle rises with mu_r (Zhou, Xu, Yu & Zulli, Powder Technol. 125 (2002) 45;
  Ai, Chen, Rotter & Ooi, Powder Technol. 206 (2011) 269): each heap steeper than the
  one of the next lower mu_r by more than 1 deg (the scatter of a flank fit on a heap
  some 15 grains high);
- at the largest mu_r, within the angles of repose of sands and of DEM heaps with
  rolling resistance in those studies, [25, 40] deg.
"""
from __future__ import annotations

import math

import numpy as np

from ..dem import ContactModel, Particles, Simulation, Walls
from ..dem.scene import Pourer
from ._common import RHO, figure, save
from .table import Row

D = 0.01
MU_R = (0.0, 0.1, 0.3)


def heap(mu_r, n_grains, floor_half, seed, rate=150.0, rest_checks=40):
    walls = Walls()
    rf = 0.5 * D
    n_floor = int(2 * floor_half / (2 * rf))
    for k in range(n_floor):
        walls.add_arc(f"floor_{k}", -floor_half + rf + 2 * rf * k, -rf, rf, 0.0, 2 * math.pi)
    model = ContactModel(e_star=2e6, friction=0.5, rolling_friction=mu_r)
    # One seed grain on the floor gives the engine its sizes; it stays part of the heap.
    p = Particles.create([0.0], [0.5 * D + 1e-4], [0.5 * D], RHO)
    # Pour from just above the apex of a 35 deg heap of n_grains (area per grain
    # pi r^2 / 0.8): a short fall keeps the grains slow and the list rebuilds rare.
    top = math.sqrt(n_grains * math.pi * (0.5 * D) ** 2 / 0.8 * math.tan(math.radians(35.0))) + 6 * D
    sim = Simulation(p, walls, model, domain=(-floor_half - 0.05, floor_half + 0.05, -0.05, top + 0.1),
                     skin=D)  # a wide skin: fewer rebuilds, each costly with the floor's many walls
    pour = Pourer((-2 * D, 2 * D, top - 3 * D, top), rate=rate, radius_range=(0.45 * D, 0.55 * D),
                  density=RHO, seed=seed, total=n_grains - 1, every=200)
    t_pour = (n_grains - 1) / rate
    sim.run(int((t_pour + 0.3) / sim.dt), observers=[pour.observer(sim)])
    for _ in range(rest_checks):  # come to rest: the fastest grain below 1 mm/s
        sim.run(int(0.1 / sim.dt))
        a = sim.p.alive
        if np.max(np.hypot(sim.p.vx[a], sim.p.vz[a])) < 1e-3:
            break
    return sim, pour


def flank_angle(x, z, r):
    """Mean flank angle (deg) from the top surface in bins of one diameter."""
    edges = np.arange(x.min() - r.max(), x.max() + D, D)
    idx = np.digitize(x, edges)
    xs, zs = [], []
    for k in np.unique(idx):
        sel = idx == k
        j = np.argmax(z[sel] + r[sel])
        xs.append(x[sel][j])
        zs.append((z[sel] + r[sel])[j])
    xs, zs = np.array(xs), np.array(zs)
    h = zs.max()
    angles = []
    for side in (xs < 0, xs > 0):
        sel = side & (zs > 0.2 * h) & (zs < 0.8 * h)
        if sel.sum() >= 3:
            angles.append(math.degrees(math.atan(abs(np.polyfit(xs[sel], zs[sel], 1)[0]))))
    return (float(np.mean(angles)) if angles else float("nan")), xs, zs


def run(quick, out_dir, seed):
    n_grains = 250 if quick else 700
    floor_half = 0.25 if quick else 0.4
    mu_rs = (MU_R[0], MU_R[-1]) if quick else MU_R
    res = []
    fig, ax = figure(figsize=(6, 3.2))
    for mu_r in mu_rs:
        sim, pour = heap(mu_r, n_grains, floor_half, seed, rest_checks=10 if quick else 40)
        p = sim.p
        a = p.alive
        ang, xs, zs = flank_angle(p.x[a], p.z[a], p.r[a])
        res.append((mu_r, ang, int(a.sum())))
        ax.plot(xs, zs, "-", label=f"mu_r = {mu_r:g}: {ang:.1f} deg ({int(a.sum())} grains)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("heap surface (m)")
    ax.legend(fontsize=7)
    save(fig, out_dir / "repose.png")
    rows = []
    src = "rises with mu_r: Zhou et al. 2002, Ai et al. 2011; band: scatter of a flank fit"
    for k, (mu_r, ang, n) in enumerate(res):
        if k == 0:
            ref, tol, ok = "the lowest", f"< angle at mu_r {mu_rs[1]:g} - 1 deg", ang < res[1][1] - 1.0
        else:
            prev = res[k - 1][1]
            ref, tol, ok = f"> {prev:.1f} (mu_r {mu_rs[k - 1]:g})", "by > 1 deg", ang > prev + 1.0
        rows.append(Row("repose", f"angle of repose, mu = 0.5, mu_r = {mu_r:g} ({n} grains)", ang, ref, tol, "deg",
                        bool(ok), src))
    top = res[-1][1]
    rows.append(Row("repose", f"angle of repose at mu_r = {MU_R[-1]:g}", top, "25-40 (sands; DEM with rolling "
                    "resistance)", "[25, 40]", "deg", bool(25.0 <= top <= 40.0), "Zhou et al. 2002; Ai et al. 2011"))
    return rows
