"""Flow-field picture (the paper's Figure 6): head contours and seepage arrows."""
from __future__ import annotations

import numpy as np

__all__ = ["plot_flow_field", "vertex_values"]


def vertex_values(triangles, cell_areas, values, n_vertices):
    """Area-weighted mean of cell values at the mesh vertices (for contours)."""
    w = np.repeat(cell_areas, 3)
    idx = triangles.ravel()
    num = np.bincount(idx, weights=w * np.repeat(values, 3), minlength=n_vertices)
    den = np.bincount(idx, weights=w, minlength=n_vertices)
    return num / np.where(den > 0, den, 1.0)


def plot_flow_field(coupling, path, window=None, n_arrows=(25, 18), levels=25,
                    title=None, dpi=150):
    """Save head contours and seepage-velocity arrows as a PNG.

    Parameters
    ----------
    coupling : SeepageCoupling
        An active coupling after at least one :meth:`update`.
    path : path-like
        Output PNG.
    window : (xmin, xmax, zmin, zmax), optional
        Region shown (m); default a 3 m x 2.5 m window around the defect.
    n_arrows : (int, int)
        Arrow grid in x and z.
    levels : int
        Number of head contour levels.

    Returns
    -------
    pathlib.Path
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Arc, Circle
    from matplotlib.tri import Triangulation
    from pathlib import Path

    if not coupling.active or coupling.head is None:
        raise ValueError("no seepage field to draw: coupling inactive or not updated")
    p = coupling.params
    fl = coupling.fluid
    if window is None:
        window = (p.xc - 1.5, p.xc + 1.5, max(0.0, p.zc - 0.7),
                  min(coupling.z_top, p.zc + p.rp + 2.0))
    x0, x1, z0, z1 = window
    hv = vertex_values(fl.triangles, fl.cell_areas, coupling.head, fl.vertices.shape[0])
    tri = Triangulation(fl.vertices[:, 0], fl.vertices[:, 1], fl.triangles)

    fig, ax = plt.subplots(figsize=(8.0, 6.0), constrained_layout=True)
    cs = ax.tricontourf(tri, hv, levels=levels, cmap="viridis")
    ax.tricontour(tri, hv, levels=cs.levels[::3], colors="k", linewidths=0.4)
    cb = fig.colorbar(cs, ax=ax, shrink=0.85, pad=0.01)
    cb.set_label("hydraulic head h (m)")

    # Arrows: direction of the seepage velocity, colour = its magnitude.
    gx, gz = np.meshgrid(np.linspace(x0, x1, n_arrows[0] + 2)[1:-1],
                         np.linspace(z0, z1, n_arrows[1] + 2)[1:-1])
    gx, gz = gx.ravel(), gz.ravel()
    cell = fl.locator.locate(gx, gz)
    ok = cell >= 0
    v = coupling.seepage_velocity()[cell[ok]]
    speed = np.hypot(v[:, 0], v[:, 1])
    unit = v / np.where(speed > 0, speed, 1.0)[:, None]
    pos = speed[speed > 0]
    norm = LogNorm(vmin=max(pos.min(), pos.max() * 1e-3), vmax=pos.max()) if pos.size else None
    q = ax.quiver(gx[ok], gz[ok], unit[:, 0], unit[:, 1], np.maximum(speed, 1e-300),
                  cmap="autumn_r", norm=norm, scale=n_arrows[0] * 1.4, width=0.003,
                  pivot="mid")
    cb2 = fig.colorbar(q, ax=ax, shrink=0.85, pad=0.01)
    cb2.set_label("seepage velocity |v| = |q|/n (m/s)")

    ax.add_patch(Circle((p.xc, p.zc), p.rp, facecolor="0.85", edgecolor="k", lw=1.0))
    half = np.degrees(np.arcsin(p.defect_width / (2 * p.rp)))
    ax.add_patch(Arc((p.xc, p.zc), 2 * p.rp, 2 * p.rp, theta1=90 - half, theta2=90 + half,
                     color="red", lw=3.0, label=f"defect W = {p.defect_width * 100:.0f} cm"))
    ax.set_xlim(x0, x1)
    ax.set_ylim(z0, z1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.legend(loc="lower right", fontsize=8)
    fl_ = coupling.boundary_fluxes()
    ax.set_title(title or (f"Steady seepage, GWL = {p.gwl:g} m: "
                           f"Q = {fl_['outflow_defect']:.3g} m$^3$/s per m"))
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
