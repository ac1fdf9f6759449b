"""Discharge of a flat-bottomed 2D silo against Beverloo's law, and where it jams.

2D Beverloo (mass flow rate per metre): ``W_dot = C rho_b sqrt(g) (W - k d)^(3/2)``,
rho_b the bulk density before discharge, d the mean diameter. One settled fill is
reused for every orifice: the floor carries inactive floor pieces for each width, and a
run switches the full-width gate off and its own pieces on (``Simulation.set_wall_active``),
so every width starts from the same packing. The rate is the slope of the discharged
mass (grains leaving the domain below the orifice, from the removal log) over a window
after the start-up transient (a width that jams is measured while it flowed, if for at
least 0.3 s of the window). ``W_dot^(2/3)`` is linear in W under the law: the fit gives
k (intercept) and C (slope).

References and bands (literature values, not fitted to this engine):
- k: 1.5 in Beverloo et al. (1961); 1.3-2.9 across the literature (Nedderman 1992), the
  band used here [1, 3].
- C in 2D: the free-fall-arch estimate sqrt(1/2) = 0.71 (an arch of span W from which
  grains fall freely); 2D experiments and simulations report values between about 0.5
  and 1.2 (the band used here).
- The law's form: R^2 of the straight-line fit of W_dot^(2/3) against W >= 0.99.
- Jamming: in 2D silos of disks the jamming probability falls from near 1 to near 0 as
  the orifice widens from about 3 to 5-6 diameters (To, Lai & Pak, PRL 86 (2001) 71;
  Janda et al., PRL 101 (2008) 248001): the largest width that jammed should lie in
  [3, 6] d. A width counts as jammed when no grain leaves for 0.5 s before the window
  ends (full setting only: the quick one's 1.2 s of discharge cannot tell).
"""
from __future__ import annotations

import copy

import numpy as np

from ..dem import ContactModel, Particles, Simulation, Walls
from ..dem.packing import lattice_fill
from ..dem.scene import WallSchedule
from ..measure import porosity
from ._common import G, RHO, figure, save
from .table import Row

D = 0.01                 # mean diameter (m); radii uniform in [0.45, 0.55] d
# Three widths over 0.9 s of discharge (100-300 grains each): the rates' counting noise
# is several percent, too much for the R^2 band; the full setting fits four or more.
QUICK_INDICATIVE = ("R^2 of W_dot^(2/3)",)
SILO = 0.3               # silo width (m): 30 d
FULL_WIDTHS = (2, 3, 4, 5, 6, 7, 8, 10)   # orifice widths in d
QUICK_WIDTHS = (5, 7, 9)


def _build(widths, height, seed):
    rng = np.random.default_rng(seed)
    x, z, r = lattice_fill(0.0, SILO, 0.0, height, 0.45 * D, 0.55 * D, rng)
    walls = Walls()
    walls.add_segment("left", 0.0, 0.0, 0.0, 2 * height)
    walls.add_segment("right", SILO, 0.0, SILO, 2 * height)
    walls.add_segment("gate", 0.0, 0.0, SILO, 0.0)
    for w in widths:
        a, b = 0.5 * (SILO - w * D), 0.5 * (SILO + w * D)
        walls.add_segment(f"floor_left_{w}", 0.0, 0.0, a, 0.0)
        walls.add_segment(f"floor_right_{w}", b, 0.0, SILO, 0.0)
    model = ContactModel(e_star=2e6, friction=0.5, rolling_friction=0.05)
    sim = Simulation(Particles.create(x, z, r, RHO), walls, model, local_damping=0.7,
                     domain=(-0.05, SILO + 0.05, -5 * D, 2 * height + 0.05))
    for w in widths:
        sim.set_wall_active(f"floor_left_{w}", False)
        sim.set_wall_active(f"floor_right_{w}", False)
    return sim


def _discharge(settled, w, window, t_max):
    sim = copy.deepcopy(settled)
    t_open = sim.time
    sched = WallSchedule([(t_open, ("activate", f"floor_left_{w}")), (t_open, ("activate", f"floor_right_{w}")),
                          (t_open, ("deactivate", "gate"))], every=1)
    sim.run(1, observers=[sched.observer(sim)])
    mass0 = float(np.sum(sim.p.m[sim.p.alive]))
    chunk = max(1, int(0.1 / sim.dt))
    jammed = False
    while sim.time - t_open < t_max:
        sim.run(chunk)
        log = sim.removed_log()
        t_last = float(log["time"].max()) if log["time"].size else t_open
        if sim.time - t_last > 0.5 and sim.time - t_open > 0.5:
            jammed = True
            break
        if log["mass"].sum() > 0.6 * mass0:
            break
    log = sim.removed_log()
    t = np.sort(log["time"]) - t_open
    m = np.cumsum(log["mass"][np.argsort(log["time"])])
    # The rate while it flows: up to the last grain out (a jam ends the window early).
    rate = np.nan
    if t.size > 20:
        sel = (t >= window[0]) & (t <= min(window[1], t[-1]))
        if sel.sum() > 10 and t[sel][-1] - t[sel][0] >= 0.3:
            rate = float(np.polyfit(t[sel], m[sel], 1)[0])
    return rate, jammed, t, m


def run(quick, out_dir, seed):
    widths = QUICK_WIDTHS if quick else FULL_WIDTHS
    height = 0.35 if quick else 0.6
    window, t_max = ((0.3, 1.2), 1.2) if quick else ((0.5, 4.0), 4.0)
    sim = _build(widths, height, seed)
    sim.run(int(0.5 / sim.dt))
    sim.set_local_damping(0.0)
    p = sim.p
    top = float(np.percentile(p.z[p.alive] + p.r[p.alive], 95))
    n = porosity(p.x, p.z, p.r, (2 * D, SILO - 2 * D, 2 * D, top - 3 * D))
    rho_b = RHO * (1.0 - n)
    res = {w: _discharge(sim, w, window, t_max) for w in widths}
    flowed = [w for w in widths if np.isfinite(res[w][0])]  # flowed for >= 0.3 s of the window
    jammed = [w for w in widths if res[w][1]]
    rows = []
    if len(flowed) >= 2:
        W = np.array(flowed, float) * D
        q = np.array([res[w][0] for w in flowed])
        y = q ** (2.0 / 3.0)
        s, b = np.polyfit(W, y, 1)
        k = -b / s / D
        C = s ** 1.5 / (rho_b * np.sqrt(G))
        r2 = 1.0 - np.sum((y - (s * W + b)) ** 2) / np.sum((y - y.mean()) ** 2)
    else:
        k = C = r2 = float("nan")
    where = f"fit over widths {list(flowed)} d"
    rows.append(Row("silo", f"Beverloo k ({where})", float(k), "1.5 (1.3-2.9)", "[1, 3]", "d",
                    bool(1.0 <= k <= 3.0), "Beverloo et al. 1961; range of the literature, Nedderman 1992"))
    rows.append(Row("silo", f"Beverloo C (2D, rho_b = {rho_b:.0f} kg/m3)", float(C), "0.71 (free-fall arch)",
                    "[0.5, 1.2]", "-", bool(0.5 <= C <= 1.2),
                    "free-fall-arch estimate sqrt(1/2); 2D experiments and DEM report about 0.5-1.2"))
    rows.append(Row("silo", "R^2 of W_dot^(2/3) against W", float(r2), "1", ">= 0.99", "-", bool(r2 >= 0.99),
                    "Beverloo's form: W_dot^(2/3) linear in W"))
    big_jam = max(jammed) if jammed else float("nan")
    if not quick:  # the quick setting's 1.2 s of discharge is too short to call a jam
        rows.append(Row("silo", f"largest width that jammed (tried {list(widths)} d)", float(big_jam),
                        "3-6 d", "[3, 6]", "d", bool(jammed and 3 <= big_jam <= 6),
                        "2D silos of disks: jamming probability falls from ~1 to ~0 between 3 and 5-6 d "
                        "(To, Lai & Pak 2001; Janda et al. 2008); one packing per width"))
    fig, axes = figure(1, 2, figsize=(8, 3.3))
    for w in widths:
        _, jam, t, m = res[w]
        axes[0].plot(t, m, label=f"W = {w} d" + (" (jammed)" if jam else ""))
    axes[0].axvspan(*window, color="0.92")
    axes[0].set_xlabel("time since opening (s)")
    axes[0].set_ylabel("discharged mass (kg/m)")
    axes[0].legend(fontsize=7)
    if flowed:
        Wd = np.array(flowed, float)
        axes[1].plot(Wd, [res[w][0] for w in flowed], "o", label="measured")
        if np.isfinite(C):
            ww = np.linspace(max(k, 0) + 0.2, max(widths) + 1, 50)
            axes[1].plot(ww, C * rho_b * np.sqrt(G) * (np.clip(ww - k, 0, None) * D) ** 1.5, "k-", lw=1,
                         label=f"Beverloo fit C = {C:.2f}, k = {k:.2f}")
    for w in jammed:
        axes[1].plot([w], [0.0], "rx")
    axes[1].set_xlabel("orifice width W / d")
    axes[1].set_ylabel("mass flow rate (kg/s per m)")
    axes[1].legend(fontsize=7)
    save(fig, out_dir / "silo.png")
    return rows
