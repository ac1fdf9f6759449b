"""Cell porosity of the fluid mesh from the particles.

Two estimates:

``"centre"`` (the paper's method, default)
    Each disk's whole area goes to the cell holding its centre:
    ``n_c = 1 - sum(pi r^2) / A_c``.  Fast (one point location per particle)
    but noisy in cells holding only a few disks, and it can go negative in a
    cell smaller than a disk; hence the bounds.
``"area"``
    Each disk's area is spread over the cells it overlaps, approximately:
    the disk is cut into 7 equal-area parts (a central disk of radius
    ``r/sqrt(7)`` and six sectors of the outer annulus), each part is given
    to the cell holding its centroid.  Exact for a cell that contains the
    whole disk; error only from parts straddling a cell edge.  A part whose
    point falls outside the fluid mesh goes to the cell of the disk centre,
    so no solid area is lost while the centre is in the mesh.  Costs seven
    locations per particle (each tried first in the disk's host cell):
    0.085 s for 146,000 particles against 0.011 s for ``"centre"``.
``"kernel"``
    The solid fraction is a field of its own, independent of the fluid cells: each
    disk's area is spread by a smooth kernel whose width is a physical length
    (``seepage.kernel_diameters`` mean diameters) and integrated over every cell,
    conserving the total solid area to round-off; see :mod:`.kernel`.  The remedy of
    unresolved CFD-DEM for cells near the particle size: the cell porosity no longer
    jumps between its bounds when the mesh is refined.
"""
from __future__ import annotations

import numpy as np

__all__ = ["disk_areas", "cell_porosity", "host_cells", "DISK_PARTS", "METHODS"]


def _disk_parts():
    """Offsets (in units of r) of the 7 equal-area parts' centroids."""
    r1 = 1.0 / np.sqrt(7.0)          # central disk holds 1/7 of the area
    half = np.pi / 6.0                # half-angle of a 60 deg sector
    # centroid radius of an annular sector r1..1 of half-angle `half`
    rc = (2.0 / 3.0) * (1.0 - r1**3) / (1.0 - r1**2) * np.sin(half) / half
    ang = np.arange(6) * (np.pi / 3.0)
    off = np.zeros((7, 2))
    off[1:, 0] = rc * np.cos(ang)
    off[1:, 1] = rc * np.sin(ang)
    return off


DISK_PARTS = _disk_parts()


def disk_areas(r):
    """Disk areas pi r^2 (m^2; volume per metre of thickness, m^3/m)."""
    r = np.asarray(r, dtype=float)
    return np.pi * r * r


def host_cells(locator, x, z, alive=None):
    """Cell of each particle centre (-1: outside the mesh or not alive)."""
    cell = locator.locate(x, z)
    if alive is not None:
        cell = np.where(np.asarray(alive, dtype=bool), cell, -1)
    return cell


METHODS = ("centre", "area", "kernel")


def cell_porosity(locator, cell_areas, x, z, r, alive=None, method="centre",
                  host=None, kernel=None):
    """Unbounded porosity of each cell (may be < 0 or = 1).

    Parameters
    ----------
    locator : TriangleLocator
    cell_areas : (nc,) ndarray
        Cell areas (m^2).
    x, z, r : (np,) array_like
        Particle centres and radii (m).
    alive : (np,) bool array_like, optional
    method : {"centre", "area", "kernel"}
    host : (np,) int ndarray, optional
        Precomputed host cells of the centres.
    kernel : KernelSolidFraction, optional
        Needed by ``method="kernel"`` (built once per mesh and kernel width).

    Returns
    -------
    n : (nc,) ndarray
        Porosity (-).
    host : (np,) ndarray
        Host cell of each centre (-1 outside / dead).
    """
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    area = disk_areas(r)
    if host is None:
        host = host_cells(locator, x, z, alive)
    nc = cell_areas.shape[0]
    inside = host >= 0
    if method == "centre":
        solid = np.bincount(host[inside], weights=area[inside], minlength=nc)
    elif method == "area":
        xi, zi, ri, hi = x[inside], z[inside], np.asarray(r, float)[inside], host[inside]
        px = (xi[None, :] + DISK_PARTS[:, 0:1] * ri[None, :]).ravel()
        pz = (zi[None, :] + DISK_PARTS[:, 1:2] * ri[None, :]).ravel()
        cell = locator.locate(px, pz, hint=hi)
        cell = np.where(cell >= 0, cell, np.tile(hi, 7))
        w = np.tile(area[inside] / 7.0, 7)
        solid = np.bincount(cell, weights=w, minlength=nc)
    elif method == "kernel":
        if kernel is None:
            raise ValueError("porosity_method 'kernel' needs a KernelSolidFraction")
        solid = kernel.solid_area(x, z, r, host)
    else:
        raise ValueError(f"seepage.porosity_method = {method!r}; allowed: "
                         + ", ".join(repr(m) for m in METHODS))
    return 1.0 - solid / cell_areas, host
