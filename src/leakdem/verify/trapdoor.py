"""Trapdoor: a strip of the floor lowered slowly under a settled bed; the load on the
door against the classical arching curve.

A bed of height H on a floor of three pieces (left, door of width B, right) with
H/B = 2, the paper's contacts (Table 2: mu 0.3, mu_r 0.3) on a softer E* for speed
(overlaps stay below 1 % of the radius). The door moves down at 0.002 m/s
(``WallSchedule.move``; v / sqrt(g d) = 0.006, local damping off) while its load F is recorded against
the initial load F0. The ground reaction curve (GRC; Iglesias, Einstein & Whitman, J. Geotech. Geoenviron.
Eng. 140(2) (2014)) falls steeply to a minimum (maximum arching) after a door
displacement of a few percent of B, then recovers towards an ultimate load; Terzaghi's
(1943) arching, a limit equilibrium with friction fully mobilised on vertical planes
through the door's edges, describes that ultimate state. Compared here:
- the displacement of the minimum, delta/B in [0, 0.10] (a few percent of B);
- the minimum below the load at the end of the travel (the recovery of the GRC);
- the load at the end of the travel against Terzaghi for a strip of half-width b,
  ``sigma_v / (gamma H) = (b / (K tan(phi) H)) (1 - exp(-K tan(phi) H / b))`` with
  Terzaghi's K = 1 and phi in [30, 36] deg, this engine's direct-shear angles of the
  Table 2 material (README, "Calibration": 35.5 deg peak): [0.32, 0.39].
The door is 10 (quick) or 20 (full) grain diameters wide: arching in a bed this coarse
is a chain-scale event, and the quick setting ends its travel at 0.06 B.
"""
from __future__ import annotations

import math

import numpy as np

from ..dem import ContactModel, Particles, Simulation, Walls
from ..dem.packing import lattice_fill
from ..dem.scene import WallSchedule
from ._common import RHO, figure, save
from .table import Row

D = 0.01
# The quick door (10 d) travels 0.06 B only: its end-of-travel load is still recovering.
QUICK_INDICATIVE = ("load ratio F/F0 over the last tenth",)
SPEED = 0.002  # m/s: grains follow the door quasi-statically (v / sqrt(g d) < 0.01)


def terzaghi_ratio(h_over_b_half, phi_deg, k=1.0):
    x = k * math.tan(math.radians(phi_deg)) * h_over_b_half
    return (1.0 - math.exp(-x)) / x


def run(quick, out_dir, seed):
    B = 0.1 if quick else 0.2
    H = 2.0 * B
    L = 4.0 * B
    rng = np.random.default_rng(seed)
    x, z, r = lattice_fill(0.0, L, 0.0, 1.25 * H, 0.45 * D, 0.55 * D, rng)
    walls = Walls()
    a, b = 0.5 * (L - B), 0.5 * (L + B)
    walls.add_segment("floor_left", 0.0, 0.0, a, 0.0)
    walls.add_segment("door", a, 0.0, b, 0.0)
    walls.add_segment("floor_right", b, 0.0, L, 0.0)
    walls.add_segment("left", 0.0, 0.0, 0.0, 2 * H)
    walls.add_segment("right", L, 0.0, L, 2 * H)
    model = ContactModel(e_star=5e6, friction=0.3, rolling_friction=0.3)
    # Deposited without friction, then frictional: a dense bed, as the project's bed is
    # made (frictional deposition locks in a loose one, which contracts over the door).
    sim = Simulation(Particles.create(x, z, r, RHO), walls, ContactModel(e_star=5e6, friction=0.0,
                     rolling_friction=0.0), local_damping=0.7, domain=(-0.05, L + 0.05, -0.5 * B, 2 * H + 0.05))
    sim.run(int(0.5 / sim.dt))
    sim.set_model(model)
    # Level the surface at H (grains above it deleted) and let it come to rest again.
    sim.delete(sim.p.z > H - 0.5 * D)
    sim.run(int(0.2 / sim.dt))
    sim.set_local_damping(0.0)  # it would slow the grains following the door
    sim.run(int(0.1 / sim.dt))
    every = max(1, int(0.002 / sim.dt))
    f0 = []
    sim.run(int(0.05 / sim.dt), observers=[(every, lambda s: f0.append(-s.wall_force("door")[1]))])
    F0 = float(np.mean(f0))
    dmax = (0.06 if quick else 0.15) * B
    t0 = sim.time + every * sim.dt
    sched = WallSchedule(WallSchedule.move("door", (0.0, -SPEED), t0, t0 + dmax / SPEED), every=every)
    z_door0 = float(sim.wgeom[sim.walls.index("door"), 1])
    disp, load = [], []

    def rec(s):
        disp.append(z_door0 - s.wgeom[s.walls.index("door"), 1])
        load.append(-s.wall_force("door")[1])

    sim.run(int((dmax / SPEED + 0.01) / sim.dt), observers=[sched.observer(sim), (every, rec)])
    disp, load = np.array(disp) / B, np.array(load) / F0
    # Smooth over 5 samples (1 % of a 0.1 m door's travel at most) before the minimum.
    k = 5
    sm = np.convolve(load, np.ones(k) / k, mode="same")
    sel = slice(k, len(sm) - k)
    i_min = int(np.argmin(sm[sel])) + k
    ratio_min, d_min = float(sm[i_min]), float(disp[i_min])
    lo, hi = terzaghi_ratio(H / (0.5 * B), 36.0), terzaghi_ratio(H / (0.5 * B), 30.0)
    end = disp >= disp[-1] - 0.1 * (disp[-1] - disp[0])  # the last tenth of the travel
    ratio_end = float(np.mean(load[end]))
    rows = [
        Row("trapdoor", "door displacement at the minimum load, delta/B", d_min, "a few % of B", "[0, 0.10]", "-",
            bool(0.0 <= d_min <= 0.10), "ground reaction curve, Iglesias et al. 2014: maximum arching "
            "within a few percent of B"),
        Row("trapdoor", f"minimum load ratio F/F0 (H/B = 2, B = {B / D:.0f} d, {len(sim.p)} grains)", ratio_min,
            f"< end-of-travel ratio {ratio_end:.3f}", "min < end", "-", bool(ratio_min < ratio_end),
            "ground reaction curve: the load recovers after maximum arching"),
        Row("trapdoor", f"load ratio F/F0 over the last tenth of the travel (to delta = {dmax / B:.2f} B)", ratio_end,
            f"{lo:.3f}-{hi:.3f}", f"[{lo:.3f}, {hi:.3f}]", "-", bool(lo <= ratio_end <= hi),
            "Terzaghi 1943 arching (ultimate state), K = 1, phi 30-36 deg (this engine's direct-shear angles)"),
    ]
    fig, ax = figure(figsize=(4.5, 3.2))
    ax.plot(disp, load, ".", ms=2, color="0.6", label="F/F0")
    ax.plot(disp[sel], sm[sel], "-", label="5-sample mean")
    ax.axhspan(lo, hi, color="0.9", label="Terzaghi K = 1, phi 30-36")
    ax.plot([d_min], [ratio_min], "rv")
    ax.set_xlabel("door displacement delta / B")
    ax.set_ylabel("door load / initial load")
    ax.legend(fontsize=7)
    save(fig, out_dir / "trapdoor.png")
    return rows
