"""A settled column of grains under a slowly rising upward hydraulic gradient lifts at
the critical gradient ``i_c = (G_s - 1)(1 - n)`` (Terzaghi).

The seepage force is the package's ``buoyancy_drag`` model (buoyancy plus the
Darcy-consistent drag ``V_p gamma_w i / (1 - n)``) with the column's porosity n measured
from the packing; the gradient rises linearly from 0 to 1.3 i_c while the load on the
bottom is recorded. Statics gives the bottom load ``W' (1 - i/i_c)`` (W' the buoyant
weight): measured are the gradient where a straight-line fit of the load below 0.8 i_c
reaches zero and the gradient where the bed first leaves the bottom. Band: 2 %, the
ramp's lag (it rises by i_c in 0.5 s or more; the column's settling time is of order
sqrt(height/g), 0.1 s, over which the load trails the ramp) and the load's fluctuation.
"""
from __future__ import annotations

import numpy as np

from ..dem import ContactModel, Particles, Simulation, Walls
from ..dem.packing import lattice_fill
from ..measure import porosity
from ..seepage.coupling import particle_force
from ._common import G, RHO, figure, save
from .table import Row, within

RHO_W = 1000.0
WIDTH = 0.1


def run(quick, out_dir, seed):
    rng = np.random.default_rng(seed)
    x, z, r = lattice_fill(0.0, WIDTH, 0.0, 0.2, 0.004, 0.005, rng)
    walls = Walls()
    walls.add_segment("bottom", 0.0, 0.0, WIDTH, 0.0)
    walls.add_segment("left", 0.0, 0.0, 0.0, 1.0, friction=0.0, rolling_friction=0.0)
    walls.add_segment("right", WIDTH, 0.0, WIDTH, 1.0, friction=0.0, rolling_friction=0.0)
    model = ContactModel(e_star=1e6, friction=0.5, rolling_friction=0.1)
    sim = Simulation(Particles.create(x, z, r, RHO), walls, model, local_damping=0.7)
    sim.run(int(0.4 / sim.dt))
    p = sim.p
    top = float(np.percentile(p.z + p.r, 95))
    n = porosity(p.x, p.z, p.r, (0.01, WIDTH - 0.01, 0.01, top - 0.02))
    gs = RHO / RHO_W
    i_c = (gs - 1.0) * (1.0 - n)
    w_eff = float(np.sum(p.m)) * G * (1.0 - 1.0 / gs)
    sim.set_local_damping(0.0)
    ramp = 0.5 if quick else 2.0  # s for the gradient to rise by i_c
    i_max = 1.3 * i_c
    t0 = sim.time
    z_id0 = dict(zip(sim.p.ids.tolist(), sim.p.z.tolist()))
    rec_i, rec_load = [], []
    every = 20

    def apply(s):
        i = min(i_max, i_c * (s.time - t0) / ramp)
        q = s.p
        fx, fz = particle_force("buoyancy_drag", q.r, np.zeros(len(q)), np.full(len(q), i),
                                np.full(len(q), n), RHO_W * G)
        q.ext_fx[:] = fx
        q.ext_fz[:] = fz
        rec_i.append(i)
        rec_load.append(-s.wall_force("bottom")[1])

    apply(sim)
    sim.run(int(1.3 * ramp / sim.dt) + every, observers=[(every, apply)])
    i_arr, load = np.array(rec_i[1:]), np.array(rec_load[1:]) / w_eff
    fit = i_arr < 0.8 * i_c
    a, b = np.polyfit(i_arr[fit], load[fit], 1)
    i_zero = -b / a
    off = np.nonzero(load < 0.01)[0]
    i_lift = float(i_arr[off[0]]) if off.size else float("nan")
    rise = np.median([sim.p.z[k] - z_id0[int(pid)] for k, pid in enumerate(sim.p.ids)])
    src = f"Terzaghi: i_c = (G_s - 1)(1 - n), G_s {gs:g}, n {n:.3f} measured; band: ramp lag and load noise"
    rows = [
        Row("fluidisation", "gradient where the fitted bottom load reaches zero", float(i_zero), f"{i_c:.4f}",
            "2 %", "-", within(float(i_zero), i_c, 0.02), src),
        Row("fluidisation", "gradient at lift-off (bottom load < 1 % of W')", i_lift, f"{i_c:.4f}", "2 %", "-",
            within(i_lift, i_c, 0.02), src),
        Row("fluidisation", "median rise of the grains at 1.3 i_c (diameters)", float(rise / 0.009), "> 0.5",
            "> 0.5 d", "d", bool(rise / 0.009 > 0.5), "above i_c the bed lifts: the grains move up"),
    ]
    fig, ax = figure(figsize=(4.5, 3.2))
    ax.plot(i_arr / i_c, load, ".", ms=2, label="bottom load / W'")
    ii = np.linspace(0, 1.3, 10)
    ax.plot(ii, np.clip(1 - ii, 0, None), "k--", lw=1, label="1 - i/i_c")
    ax.axvline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel("i / i_c")
    ax.set_ylabel("bottom load / buoyant weight")
    ax.legend(fontsize=8)
    save(fig, out_dir / "fluidisation.png")
    return rows
