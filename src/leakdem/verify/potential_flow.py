"""Darcy flow past the impermeable pipe: the head around a cylinder of radius a in a
uniform gradient i is the potential-flow solution ``h = -i (r + a^2/r) cos(theta)``.

The fluid domain is the seepage mesher's (a box minus the pipe, ``seepage.mesh``) with
the pipe in the middle and a vanishing opening; the analytic head is imposed on the
whole outer boundary, so the exact solution of the discrete problem's continuous
counterpart is the analytic one, and what is measured is the solver's error with the
no-flow pipe. Checked: the amplitude of the head on the pipe, ``2 i a`` (potential flow
doubles the far-field head variation at the surface), and the largest error anywhere
relative to that amplitude. Bands: 1 % and 2 %, the second-order error of the
two-point-flux scheme at cells of a/25 (full) and a/15 (quick) at the pipe (twice that
far from it) plus the chords standing in for the circle (1 - cos(pi/n) < 0.2 % of the
radius for the n >= 50 pipe faces: 55 quick, 91 full).
"""
from __future__ import annotations

import numpy as np

from ..seepage.darcy import DarcySolver, load_fluid_mesh
from ..seepage.mesh import MeshGeometry, build_mesh_file
from ._common import figure, save
from .table import Row, within

A = 0.5        # pipe radius (m), the paper's
SIDE = 4.0     # box side (m)
I_FAR = 0.1    # far-field gradient (-)


def analytic(x, z):
    dx, dz = x - 0.5 * SIDE, z - 0.5 * SIDE
    r2 = np.maximum(dx * dx + dz * dz, 1e-300)
    return -I_FAR * dx * (1.0 + A * A / r2)


def run(quick, out_dir, seed):
    h_pipe = A / (15 if quick else 25)
    geom = MeshGeometry(width=SIDE, z_top=SIDE, xc=0.5 * SIDE, zc=0.5 * SIDE, rp=A, defect_width=0.02,
                        h_far=2 * h_pipe, h_defect=h_pipe, refine_radius=A)
    fl = load_fluid_mesh(build_mesh_file(geom, out_dir / "mesh"))
    fc = fl.face_centres
    h_faces = analytic(fc[:, 0], fc[:, 1])
    s = DarcySolver(fl, {"top": h_faces, "walls": h_faces}, tolerance=1e-12)
    hc = s.solve(np.ones(fl.n_cells))
    cc = fl.cell_centres
    exact = analytic(cc[:, 0], cc[:, 1])
    scale = 2.0 * I_FAR * A
    err = float(np.max(np.abs(hc - exact)) / scale)
    # Head at the pipe: the cells on its faces, fitted with amp cos(theta) and compared with
    # the analytic field at the same cell centres.
    pipe = fl.boundary["pipe"] | fl.boundary["defect"]
    cells = fl.face_cells[pipe, 0]
    xf, zf = fc[pipe, 0] - 0.5 * SIDE, fc[pipe, 1] - 0.5 * SIDE
    th = np.arctan2(zf, xf)
    h_surf = hc[cells]
    h_surf_exact_at_cells = exact[cells]  # like with like: the analytic head at the same cells
    amp = float(np.linalg.lstsq(-np.cos(th)[:, None], h_surf, rcond=None)[0][0])
    amp_exact = float(np.linalg.lstsq(-np.cos(th)[:, None], h_surf_exact_at_cells, rcond=None)[0][0])
    ratio = amp / amp_exact
    n_faces = int(pipe.sum())
    rows = [
        Row("potential_flow", f"head amplitude on the pipe / analytic ({n_faces} pipe faces)", ratio, "1", "1 %", "-",
            within(ratio, 1.0, 0.01),
            "potential flow past a cylinder: h = -i (r + a^2/r) cos(theta), 2 i a on the surface; "
            "band: second-order FV error at the pipe cells"),
        Row("potential_flow", "max |h - h_exact| / (2 i a), whole domain", err, "0", "2 %", "-", err <= 0.02,
            "as above; band: FV error plus chords for the circle"),
    ]
    fig, axes = figure(1, 2, figsize=(8, 3.4))
    tc = axes[0].tripcolor(fl.vertices[:, 0], fl.vertices[:, 1], fl.triangles, hc, cmap="coolwarm")
    axes[0].set_aspect("equal")
    axes[0].set_title("head (m)", fontsize=9)
    fig.colorbar(tc, ax=axes[0])
    o = np.argsort(th)
    axes[1].plot(np.degrees(th[o]), h_surf[o], ".", ms=3, label="FiPy, cells at the pipe")
    axes[1].plot(np.degrees(th[o]), h_surf_exact_at_cells[o], "-", lw=1, label="analytic at the same cells")
    axes[1].set_xlabel("theta (deg)")
    axes[1].set_ylabel("head (m)")
    axes[1].legend(fontsize=7)
    save(fig, out_dir / "potential_flow.png")
    return rows
