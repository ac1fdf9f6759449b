import time

import numpy as np

from leakdem.seepage.locate import TriangleLocator
from leakdem.seepage.porosity import cell_porosity


def square_mesh(nx=4, L=1.0):
    """Structured triangulation of [0,L]^2: nx*nx squares, two triangles each."""
    g = np.linspace(0.0, L, nx + 1)
    X, Z = np.meshgrid(g, g)
    v = np.stack([X.ravel(), Z.ravel()], axis=1)
    tris = []
    for j in range(nx):
        for i in range(nx):
            a = j * (nx + 1) + i
            b, c, d = a + 1, a + nx + 2, a + nx + 1
            tris += [(a, b, c), (a, c, d)]
    t = np.array(tris)
    p = v[t]
    area = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    return v, t, area


def test_locator_matches_brute_force():
    v, t, _ = square_mesh(7)
    loc = TriangleLocator(v, t)
    rng = np.random.default_rng(1)
    x, z = rng.uniform(-0.1, 1.1, 5000), rng.uniform(-0.1, 1.1, 5000)
    got = loc.locate(x, z)
    from matplotlib.tri import Triangulation
    ref = Triangulation(v[:, 0], v[:, 1], t).get_trifinder()(x, z)
    inside = (x > 1e-9) & (x < 1 - 1e-9) & (z > 1e-9) & (z < 1 - 1e-9)
    assert np.all(got[~((x >= 0) & (x <= 1) & (z >= 0) & (z <= 1))] == -1)
    # points on shared edges may go to either neighbour: compare by containment
    same = got[inside] == ref[inside]
    assert same.mean() > 0.999
    # a hint (right, wrong or -1) never changes the answer off shared edges
    hint = np.where(rng.random(x.size) < 0.5, ref, rng.integers(-1, len(t), x.size))
    assert np.mean(loc.locate(x, z, hint=hint)[inside] == ref[inside]) > 0.999


def test_locator_speed_100k_points():
    v, t, _ = square_mesh(100)  # 20k triangles
    loc = TriangleLocator(v, t)
    rng = np.random.default_rng(2)
    x, z = rng.uniform(0, 1, 100_000), rng.uniform(0, 1, 100_000)
    loc.locate(x, z)  # compile / load cache
    t0 = time.perf_counter()
    cell = loc.locate(x, z)
    dt = time.perf_counter() - t0
    assert np.all(cell >= 0)
    assert dt < 0.2  # ~0.01-0.03 s measured; loose for a loaded machine


def test_porosity_square_lattice_exact():
    # Square lattice of disks (spacing s = square size, radius 0.3 s), one at
    # the centre of each square of a 4 x 4 mesh.  Each square (its two
    # triangles together) must have porosity 1 - pi (0.3 s)^2 / s^2 exactly,
    # with both methods (the 7 parts of a disk stay inside its square).
    nx = 4
    v, t, area = square_mesh(nx)
    loc = TriangleLocator(v, t)
    s = 1.0 / nx
    c = (np.arange(nx) + 0.5) * s
    X, Z = np.meshgrid(c, c)
    x, z = X.ravel(), Z.ravel()
    r = np.full(x.size, 0.3 * s)
    expected = 1.0 - np.pi * (0.3 * s) ** 2 / s**2
    for method in ("centre", "area"):
        n, host = cell_porosity(loc, area, x, z, r, method=method)
        pair = 1.0 - (1.0 - n).reshape(-1, 2).sum(axis=1) * 0.5  # two equal halves
        assert np.allclose(pair, expected, atol=1e-12), method
        assert np.all(host >= 0)


def test_porosity_centre_binning_single_cell():
    # Two triangles = the unit box; a lattice of 10x10 disks off the diagonal
    # bins exactly per triangle; the box porosity is 1 - N pi r^2.
    v, t, area = square_mesh(1)
    loc = TriangleLocator(v, t)
    g = (np.arange(10) + 0.5) / 10 + 0.013  # shifted off the diagonal
    X, Z = np.meshgrid(g[:-1], g[:-1])
    x, z = X.ravel(), Z.ravel()
    r = np.full(x.size, 0.02)
    n, host = cell_porosity(loc, area, x, z, r, method="centre")
    solid = np.bincount(host, weights=np.pi * r**2, minlength=2)
    assert np.allclose(n, 1.0 - solid / area, atol=1e-14)
    assert np.isclose(np.sum((1 - n) * area), x.size * np.pi * 0.02**2, rtol=1e-12)


def test_porosity_alive_and_outside():
    v, t, area = square_mesh(2)
    loc = TriangleLocator(v, t)
    x = np.array([0.2, 0.7, 2.0])
    z = np.array([0.1, 0.6, 0.5])
    r = np.array([0.05, 0.05, 0.05])
    alive = np.array([True, False, True])
    n, host = cell_porosity(loc, area, x, z, r, alive=alive)
    assert host[1] == -1 and host[2] == -1 and host[0] >= 0
    assert np.isclose(np.sum((1 - n) * area), np.pi * 0.05**2, rtol=1e-12)


def test_area_method_spreads_a_straddling_disk():
    # A disk centred on the vertical edge x = 0.5 of a 2x2 square mesh puts
    # about half its area on each side; the centre method puts all on one.
    v, t, area = square_mesh(2)
    loc = TriangleLocator(v, t)
    x, z, r = np.array([0.5]), np.array([0.2]), np.array([0.1])
    n, _ = cell_porosity(loc, area, x, z, r, method="area")
    solid = (1 - n) * area
    left = solid[(v[t][:, :, 0].mean(1) < 0.5)].sum()
    assert np.isclose(solid.sum(), np.pi * 0.01, rtol=1e-12)
    assert abs(left / solid.sum() - 0.5) < 0.15  # 7-part approximation
