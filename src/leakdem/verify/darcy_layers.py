"""Two soil layers, K and 10 K, in series and in parallel to the flow: the effective
conductivity is the harmonic mean across the layers and the arithmetic mean along them.

A unit square, the interface at z = 0.5037 (off the mesh faces, so cut cells are
tested), the layers given to the Darcy solver as ``layers`` (area-weighted in cut cells,
the layers' own means on faces). Band: 1 %, what ``tests/seepage/test_seepage_layers.py``
holds the solver to at cells of 1/50 of the domain (measured there -0.5 % and +0.6 %).
"""
from __future__ import annotations

import numpy as np

from ..seepage.darcy import DarcySolver, load_fluid_mesh
from ._common import figure, save
from .table import Row, within

Z_I = 0.5037
CONTRAST = 10.0


def unit_square_mesh(path, h):
    """Triangles of size h on the unit square; curves left/right/bottom/top."""
    import gmsh

    from ..seepage.mesh import _GMSH_LOCK
    with _GMSH_LOCK:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.model.add("square")
            s = gmsh.model.occ.addRectangle(0, 0, 0, 1, 1)
            gmsh.model.occ.synchronize()
            for _, c in gmsh.model.getBoundary([(2, s)], oriented=False):
                x, y, _ = gmsh.model.occ.getCenterOfMass(1, c)
                name = ("bottom" if y < 1e-9 else "top" if y > 1 - 1e-9 else "left" if x < 1e-9 else "right")
                gmsh.model.addPhysicalGroup(1, [c], name=name)
            gmsh.model.addPhysicalGroup(2, [s], name="fluid")
            gmsh.option.setNumber("Mesh.MeshSizeMin", h)
            gmsh.option.setNumber("Mesh.MeshSizeMax", h)
            gmsh.option.setNumber("Mesh.RandomFactor", 1e-9)
            gmsh.model.mesh.generate(2)
            gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
            gmsh.write(str(path))
        finally:
            gmsh.finalize()
    return path


def run(quick, out_dir, seed):
    h = 1.0 / 50
    fl = load_fluid_mesh(unit_square_mesh(out_dir / "darcy_layers.msh", h))
    layers = [(Z_I, 2.0, CONTRAST)]
    arith = Z_I + CONTRAST * (1 - Z_I)
    harm = 1.0 / (Z_I + (1 - Z_I) / CONTRAST)
    res = {}
    for label, inlet, outlet in (("parallel", "left", "right"), ("series", "bottom", "top")):
        s = DarcySolver(fl, {inlet: 1.0, outlet: 0.0}, tolerance=1e-12, layers=layers)
        hd = s.solve(np.ones(fl.n_cells))
        res[label] = (s.boundary_flux(outlet), hd)
    rows = []
    src = "K_eff: arithmetic mean along layers, harmonic across; band: the solver's layer test at h = 1/50"
    for label, ref in (("parallel", arith), ("series", harm)):
        q = res[label][0]
        rows.append(Row("darcy_layers", f"K_eff/K1, {label} (K2/K1 = {CONTRAST:g})", q, f"{ref:.4f}", "1 %", "-",
                        within(q, ref, 0.01), src))
    fig, axes = figure(1, 2, figsize=(7, 3.2))
    for ax, (label, (q, hd)) in zip(axes, res.items()):
        tc = ax.tripcolor(fl.vertices[:, 0], fl.vertices[:, 1], fl.triangles, hd, cmap="viridis")
        ax.axhline(Z_I, color="w", lw=1)
        ax.set_title(f"{label}: K_eff/K1 = {q:.3f}", fontsize=9)
        ax.set_aspect("equal")
        fig.colorbar(tc, ax=ax, label="head (m)")
    save(fig, out_dir / "darcy_layers.png")
    return rows
