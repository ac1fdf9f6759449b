import numpy as np
import pytest

from lattices import hex_lattice, square_lattice
from leakdem.measure import (make_grid, peak_stress, shoulder_peaks, stress_circles,
                             stress_grid, wall_cell_mask)

A = 0.01    # disk radius (m)
F = 500.0   # contact force (N/m)


@pytest.fixture(scope="module")
def square():
    return square_lattice(60, 62, A, F)


def _interior(sf, margin=1):
    return (slice(margin, sf.z.size - margin), slice(margin, sf.x.size - margin))


@pytest.mark.parametrize("method", ["point", "branch"])
def test_square_lattice_uniaxial(square, method):
    x, z, c = square
    # grid shifted by half a spacing in z so no contact point sits on a cell edge
    bounds = (0.0, 60 * 2 * A, A, A + 6 * 20 * A)
    sf = stress_grid(c["cx"], c["cz"], c["fx"], c["fz"], c["lx"], c["lz"], bounds, 20 * A,
                     method=method, xi=x[c["i"]], zi=z[c["i"]])
    assert sf.szz.shape == (6, 6)
    target = F / (2 * A)   # applied vertical load per unit width / cell width
    s = _interior(sf, 0)
    assert np.allclose(sf.szz[s], target, rtol=0.01)
    assert np.allclose(sf.sxx, 0.0, atol=1e-9 * target)
    assert np.allclose(sf.sxz, 0.0, atol=1e-9 * target)


def test_branch_split_conserves_total(square):
    x, z, c = square
    bounds = (0.0, 1.2, 0.0, 1.24)
    tot_zz = np.sum(c["fz"] * c["lz"])
    for cell in (0.013, 0.05, 0.3):
        sf = stress_grid(c["cx"], c["cz"], c["fx"], c["fz"], c["lx"], c["lz"], bounds, cell,
                         method="branch", xi=x[c["i"]], zi=z[c["i"]])
        area = sf.grid.dx * sf.grid.dz
        assert np.isclose(sf.szz.sum() * area, tot_zz, rtol=1e-12)


def test_hex_lattice_isotropic():
    x, z, c = hex_lattice(60, 70, A, F)
    # a cell spanning whole numbers of lattice periods in x and z
    h = np.sqrt(3.0) * A
    bounds = (0.2, 1.0, A + 10.5 * h, A + 56.5 * h)
    sf = stress_grid(c["cx"], c["cz"], c["fx"], c["fz"], c["lx"], c["lz"], bounds, (0.8, 46 * h),
                     method="branch", xi=x[c["i"]], zi=z[c["i"]])
    expect = np.sqrt(3.0) * F / (2 * A)
    assert sf.sxx[0, 0] == pytest.approx(sf.szz[0, 0], rel=0.01)
    assert sf.szz[0, 0] == pytest.approx(expect, rel=0.02)
    assert abs(sf.sxz[0, 0]) < 0.01 * expect


def test_wall_contact_term():
    # one disk of radius A resting on a floor; the floor pushes up with F at its base
    wall = (np.array([0.5]), np.array([0.0]), np.array([0.0]), np.array([F]),
            np.array([0.5]), np.array([A]))
    e = np.empty(0)
    sf = stress_grid(e, e, e, e, e, e, (0.0, 1.0, 0.0, 1.0), 1.0, wall=wall)
    assert sf.szz[0, 0] == pytest.approx(F * A / 1.0)
    sfb = stress_grid(e, e, e, e, e, e, (0.0, 1.0, 0.0, 1.0), 1.0, wall=wall, method="branch",
                      xi=e, zi=e)
    assert sfb.szz[0, 0] == pytest.approx(F * A)


def test_circles(square):
    x, z, c = square
    szz, sxx, sxz, n = (lambda r: (r[1], r[0], r[2], r[3]))(
        stress_circles(c["cx"], c["cz"], c["fx"], c["fz"], c["lx"], c["lz"],
                       [[0.6, 0.6], [0.4, 0.8]], 0.2))
    assert np.allclose(szz, F / (2 * A), rtol=0.03)
    assert np.all(sxx == 0) and np.all(n > 100)


def test_make_grid_fits_bounds():
    g = make_grid((0, 8, 0, 4), 0.1)
    assert g.x.size == 80 and g.z.size == 40
    assert g.dx == pytest.approx(0.1) and g.x_edges[-1] == 8


def test_wall_mask():
    g = make_grid((0, 8, 0, 4), 0.5)
    m = wall_cell_mask(g, box=(0, 8, 0), circles=[(4.0, 1.0, 0.5)])
    assert m[:, 0].all() and m[:, -1].all() and m[0, :].all()
    assert not m[-1, 1:-1].any()            # free surface not masked
    iz, ix = int(1.0 / 0.5), int(4.0 / 0.5)
    assert m[iz, ix] and m[iz - 1, ix - 1]  # cells at the pipe
    assert not m[5, 3]


def _two_hump_field():
    x = np.linspace(0.05, 7.95, 80)
    z = np.linspace(0.05, 3.95, 40)
    X, Z = np.meshgrid(x, z)
    base = 22e3 * (4.0 - Z)                  # overburden grows with depth
    hump = (77e3 - base) * np.exp(-((X - 3.25) ** 2 + (Z - 2.45) ** 2) / 0.05)
    hump2 = (70e3 - base) * np.exp(-((X - 4.85) ** 2 + (Z - 2.05) ** 2) / 0.05)
    hole = -0.8 * base * np.exp(-((X - 4.0) ** 2) / 0.02) * (Z > 1.5)
    return x, z, base + hump + hump2 + hole


def test_shoulder_peaks():
    x, z, f = _two_hump_field()
    sh = shoulder_peaks(x, z, f, x_axis=4.0, z_band=(1.5, 3.5))
    assert sh.left.x == pytest.approx(3.25) and sh.left.z == pytest.approx(2.45)
    assert sh.right.x == pytest.approx(4.85) and sh.right.z == pytest.approx(2.05)
    assert sh.left.value == pytest.approx(77e3, rel=1e-3)
    assert sh.max == sh.left
    # the deep overburden maximum lies outside the band and is not a shoulder
    pk = peak_stress(x, z, f)
    assert pk.z < 0.1
    g = make_grid((0, 8, 0, 4), 0.1)
    ex = wall_cell_mask(g, box=(0, 8, 0), margin=1.0)
    pk2 = peak_stress(x, z, f, exclude=ex, region=(0, 8, 2.0, 4.0))
    assert pk2.x == pytest.approx(3.25) and pk2.value == pytest.approx(77e3, rel=1e-3)


def test_bad_arguments():
    e = np.zeros(3)
    with pytest.raises(ValueError, match="method"):
        stress_grid(e, e, e, e, e, e, (0, 1, 0, 1), 0.5, method="split")
    with pytest.raises(ValueError, match="xi"):
        stress_grid(e, e, e, e, e, e, (0, 1, 0, 1), 0.5, method="branch")
    with pytest.raises(ValueError, match="cell"):
        stress_grid(e, e, e, e, e, e, (0, 1, 0, 1), -0.5)
    with pytest.raises(ValueError, match="bounds"):
        stress_grid(e, e, e, e, e, e, (1, 0, 0, 1), 0.5)
    with pytest.raises(ValueError, match="lz"):
        stress_grid(e, e, e, e, e, np.zeros(2), (0, 1, 0, 1), 0.5)
    x, z, f = _two_hump_field()
    with pytest.raises(ValueError, match="z_band"):
        shoulder_peaks(x, z, f, x_axis=4.0, z_band=(3.0, 1.0))
    with pytest.raises(ValueError, match="field"):
        peak_stress(x, z, f.T)
