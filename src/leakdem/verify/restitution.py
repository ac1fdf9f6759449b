"""Head-on collision of two disks at radius ratios 1, 2, 4 against the analytic
restitution of the linear spring-dashpot, ``e = exp(-pi beta / sqrt(1 - beta^2))``.

The linear law's dashpot ``c = 2 beta sqrt(m_c kn)`` uses the pair's reduced mass, so the
restitution is the same whatever the radius (and mass) ratio; the check is that the
engine keeps it so. Bands: 2 % at 0.1 x the critical step, the band of the suite's own
restitution test (``tests/dem/test_contact_laws.py``, at 0.1 and 0.2 x critical): the
centred-difference integration loses energy in a contact resolved by some tens of steps.
Where the first contact step falls within a step (the arrival phase) moves e by up to
about 1/N for N steps in contact (2.2 % for equal disks at 0.1 x critical): the row is
the mean over four phases, its label gives their range. At a quarter of that step the same collision must come within 0.5 %, since the
integration error falls with the step (a law error would not).
"""
from __future__ import annotations

import numpy as np

from ..dem import ContactModel, Particles, Simulation, Walls
from ._common import RHO, figure, save
from .table import Row, within

RATIOS = (1.0, 2.0, 4.0)
R0 = 0.005
V0 = 0.2        # m/s approach speed
SAFETY = 0.1    # fraction of the critical step
FINE = 0.025    # the convergence check's step


def collide(ratio, model, safety=SAFETY, phase=0.0):
    """Return (e, steps in contact) of a head-on impact of disks R0 and ratio * R0;
    ``phase`` (0-1) shifts the initial gap by that fraction of one step's travel."""
    r1, r2 = R0, ratio * R0
    probe = Simulation(Particles.create([0.0, 1.0], [0.0, 0.0], [r1, r2], RHO), Walls(), model,
                       gravity=(0.0, 0.0), timestep_safety=safety, domain=(-2.0, 2.0, -1.0, 1.0))
    gap = 1e-4 + phase * V0 * probe.dt
    p = Particles.create([0.0, r1 + r2 + gap], [0.0, 0.0], [r1, r2], RHO,
                         vx=[V0, 0.0], vz=[0.0, 0.0])
    sim = Simulation(p, Walls(), model, gravity=(0.0, 0.0), timestep_safety=safety,
                     domain=(-1.0, 1.0, -1.0, 1.0))
    in_contact = 0
    touched = False
    for _ in range(200000):
        sim.run(1)
        q = sim.p
        o = np.argsort(q.ids)
        d = abs(q.x[o[1]] - q.x[o[0]])
        if d < r1 + r2:
            touched = True
            in_contact += 1
        elif touched:
            break
    q = sim.p
    o = np.argsort(q.ids)
    e = (q.vx[o[1]] - q.vx[o[0]]) / V0
    return float(e), in_contact


def run(quick, out_dir, seed):
    model = ContactModel(e_star=5e7, normal_damping=0.2, friction=0.3, rolling_friction=0.0)
    e_ref = model.restitution
    rows, got = [], []
    src = ("linear spring-dashpot, beta 0.2: e = exp(-pi b/sqrt(1-b^2)); band: the suite's restitution "
           "test (integration error at 0.1 x critical step)")
    for ratio in RATIOS:
        # Where the first contact step falls within a step shifts e by up to ~1/N: the
        # mean over four arrival phases is the integration's systematic error.
        es, ns = zip(*(collide(ratio, model, phase=k / 4) for k in range(4)))
        e = float(np.mean(es))
        got.append(e)
        rows.append(Row("restitution", f"e, R2/R1 = {ratio:g}, dt 0.1 crit (mean of 4 arrival phases, "
                        f"{min(es):.4f}-{max(es):.4f}; {min(ns)}-{max(ns)} steps in contact)", e,
                        f"{e_ref:.4f}", "2 %", "-", within(e, e_ref, 0.02), src))
    fine = []
    for ratio in RATIOS:
        e, n_c = collide(ratio, model, FINE)
        fine.append(e)
        rows.append(Row("restitution", f"e, R2/R1 = {ratio:g}, dt 0.025 crit ({n_c} steps in contact)", e,
                        f"{e_ref:.4f}", "0.5 %", "-", within(e, e_ref, 0.005),
                        "as above; band: the integration error shrinks with the step, a law error would not"))
    fig, ax = figure(figsize=(4.5, 3.2))
    ax.plot(RATIOS, got, "o", label="dt = 0.1 crit")
    ax.plot(RATIOS, fine, "s", mfc="none", label="dt = 0.025 crit")
    ax.axhline(e_ref, color="k", lw=1, label=f"analytic {e_ref:.4f}")
    ax.fill_between([0.5, 4.5], e_ref * 0.98, e_ref * 1.02, color="0.9", label="2 % band")
    ax.set_xlabel("radius ratio R2/R1")
    ax.set_ylabel("restitution e")
    ax.set_xlim(0.5, 4.5)
    ax.legend(fontsize=8)
    save(fig, out_dir / "restitution.png")
    return rows
