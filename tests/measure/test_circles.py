"""Measurement circles read from a fine cell map (leakdem.measure.circles)."""
import numpy as np
import pytest

from leakdem.measure.circles import circle_average, circle_valid, stencil, window_peaks
from leakdem.measure.stress import make_grid, stress_grid, wall_cell_mask

GRID = make_grid((0.0, 8.0, 0.0, 4.0), 0.1)   # the default scene's fine cells
X, Z = GRID.x, GRID.z


def test_stencil_holds_the_cells_whose_centres_lie_within_the_radius():
    di, dj = stencil(0.1, 0.1, 0.2)
    assert di.size == 13                                    # 1 + 4 + 4 + 4: a disk of radius 2 cells
    assert np.all(np.hypot(0.1 * di, 0.1 * dj) <= 0.2 + 1e-12)
    assert stencil(0.1, 0.1, 0.05)[0].size == 1             # smaller than a cell: the cell itself
    assert stencil(0.4, 0.4, 0.2)[0].size == 1              # a coarse map: a circle is one cell


def test_a_uniform_field_reads_its_value_in_every_whole_circle():
    f = np.full((Z.size, X.size), 37e3)
    c = circle_average(X, Z, f, 0.2)
    inside = np.isfinite(c)
    assert c[inside] == pytest.approx(37e3)
    # Circles cut by the map's edge are not circles: two cells from each edge are NaN.
    assert not inside[:2].any() and not inside[:, -2:].any() and inside[2:-2, 2:-2].all()


def test_a_linear_field_reads_its_value_at_the_centre():
    # sigma = a + b x + c z: the stencil is symmetric, so its mean is the centre's value.
    XX, ZZ = np.meshgrid(X, Z)
    f = 10e3 + 2e3 * XX + 15e3 * (4.0 - ZZ)
    c = circle_average(X, Z, f, 0.2)
    ok = np.isfinite(c)
    assert np.abs(c[ok] - f[ok]).max() < 1e-6


def test_samples_are_carried_through_and_match_the_contacts_in_the_covered_cells():
    rng = np.random.default_rng(0)
    n = 4000
    cx, cz = rng.uniform(0, 8, n), rng.uniform(0, 4, n)
    fx, fz = rng.normal(0, 1, n), rng.uniform(100, 200, n)
    lx, lz = rng.normal(0, 0.01, n), rng.uniform(0.01, 0.03, n)
    fine = stress_grid(cx, cz, fx, fz, lx, lz, (0.0, 8.0, 0.0, 4.0), 0.1)
    maps = np.stack([fine.szz, 2 * fine.szz])
    c = circle_average(X, Z, maps, 0.2)
    assert c.shape == maps.shape and c[1] == pytest.approx(2 * c[0], nan_ok=True)
    # The circle at (4.05, 2.05): the contacts of its 13 cells over their area.
    iz, ix = 20, 40
    di, dj = stencil(0.1, 0.1, 0.2)
    ci, cj = np.floor(cz / 0.1).astype(int), np.floor(cx / 0.1).astype(int)
    cells = {(iz + a, ix + b) for a, b in zip(di, dj)}
    inside = np.array([(i, j) in cells for i, j in zip(ci, cj)])
    assert c[0, iz, ix] == pytest.approx((fz * lz)[inside].sum() / (13 * 0.01))


def test_circles_touching_a_wall_or_the_pipe_are_not_valid():
    excl = wall_cell_mask(GRID, box=(0.0, 8.0, 0.0), circles=[(4.0, 1.0, 0.5)])
    ok = circle_valid(X, Z, 0.2, excl)
    XX, ZZ = np.meshgrid(X, Z)
    # A valid circle's centre is more than its radius plus half a cell from a wall and
    # from the pipe (its cells would touch them otherwise).
    assert np.all(XX[ok] > 0.2 + 0.1) and np.all(XX[ok] < 8.0 - 0.3) and np.all(ZZ[ok] > 0.3)
    assert np.all(np.hypot(XX[ok] - 4.0, ZZ[ok] - 1.0) > 0.5 + 0.2)
    # beside the pipe at the springline, one radius and a cell away: valid
    assert ok[np.argmin(np.abs(Z - 1.05)), np.argmin(np.abs(X - 4.85))]
    assert not ok[np.argmin(np.abs(Z - 1.05)), np.argmin(np.abs(X - 4.65))]


def test_window_peaks_per_sample():
    m = np.zeros((3, Z.size, X.size))
    m[0, 10, 20] = 5.0
    m[1, 30, 70] = 7.0
    m[2, 30, 70] = 9.0
    m[2, 10, 20] = 8.0
    w = np.zeros((Z.size, X.size), bool)
    w[:, :50] = True                                       # the right half is outside
    p = window_peaks(X, Z, m, w)
    assert p.value.tolist() == [5.0, 0.0, 8.0]
    assert p.x[0] == pytest.approx(X[20]) and p.z[2] == pytest.approx(Z[10])
    assert np.isnan(window_peaks(X, Z, m, np.zeros_like(w)).value).all()


def test_uneven_centres_are_refused():
    with pytest.raises(ValueError, match="evenly spaced"):
        circle_average([0.0, 0.1, 0.3], [0.0, 0.1], np.zeros((2, 3)), 0.1)
