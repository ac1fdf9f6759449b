"""Hand-built contact lists for the measurement tests."""

import numpy as np


def square_lattice(ncol, nrow, a, F):
    """Square packing of disks of radius a, centres (a + 2a i, a + 2a k).

    Vertical contacts carry a compressive force F (N/m); horizontal ones none.
    Returns particle centres and a dict of contact arrays.
    """
    ii, kk = np.meshgrid(np.arange(ncol), np.arange(nrow))
    ii, kk = ii.ravel(), kk.ravel()
    x = a + 2 * a * ii
    z = a + 2 * a * kk
    pid = lambda i, k: k * ncol + i  # noqa: E731
    rows = []
    for k in range(nrow):
        for i in range(ncol):
            if k + 1 < nrow:
                rows.append((pid(i, k), pid(i, k + 1), 0.0, 1.0, F))
            if i + 1 < ncol:
                rows.append((pid(i, k), pid(i + 1, k), 1.0, 0.0, 0.0))
    return x, z, _contacts(x, z, rows, a)


def hex_lattice(ncol, nrow, a, F):
    """Hexagonal packing, every contact compressed by F along its normal."""
    h = np.sqrt(3.0) * a
    xs, zs, idx = [], [], {}
    for k in range(nrow):
        for i in range(ncol):
            idx[(i, k)] = len(xs)
            xs.append(a + 2 * a * i + (a if k % 2 else 0.0))
            zs.append(a + h * k)
    x, z = np.array(xs), np.array(zs)
    rows = []
    for (i, k), p in idx.items():
        nbrs = [(i + 1, k)]
        if k % 2:
            nbrs += [(i, k + 1), (i + 1, k + 1)]
        else:
            nbrs += [(i - 1, k + 1), (i, k + 1)]
        for q in nbrs:
            if q in idx:
                j = idx[q]
                lx, lz = x[j] - x[p], z[j] - z[p]
                L = np.hypot(lx, lz)
                rows.append((p, j, lx / L, lz / L, F))
    return x, z, _contacts(x, z, rows, a)


def _contacts(x, z, rows, a):
    r = np.array(rows)
    i, j = r[:, 0].astype(int), r[:, 1].astype(int)
    nx, nz, fn = r[:, 2], r[:, 3], r[:, 4]
    lx, lz = x[j] - x[i], z[j] - z[i]
    return dict(i=i, j=j, cx=x[i] + a * nx, cz=z[i] + a * nz, nx=nx, nz=nz, fn=fn,
                fx=fn * nx, fz=fn * nz, lx=lx, lz=lz)
