import numpy as np
import pytest

from lattices import square_lattice
from leakdem.measure import (coordination_number, contact_counts, displacement_grid,
                             kinetic_energy, peak_vertical_displacement)


def test_peak_vertical_displacement():
    z0 = np.array([1.0, 2.0, 3.0, 4.0])
    z = np.array([0.9, 1.5, 3.2, 1.0])
    alive = np.array([True, True, True, False])
    pk = peak_vertical_displacement(z, z0, alive=alive, x=np.arange(4.0))
    assert pk.value == pytest.approx(0.5) and pk.index == 1 and pk.x == 1.0
    pk = peak_vertical_displacement(z, z0, mode="abs", mask=np.array([1, 0, 1, 0], bool))
    assert pk.value == pytest.approx(0.2) and pk.index == 2
    assert np.isnan(peak_vertical_displacement(z, z0, alive=np.zeros(4, bool)).value)


def test_displacement_grid():
    x0 = np.array([0.25, 0.75, 0.25])
    z0 = np.array([0.75, 0.75, 0.25])
    x, z = x0.copy(), z0 - np.array([0.0, 0.1, 0.2])
    f = displacement_grid(x, z, x0, z0, (0, 1, 0, 1), 0.5)
    assert f.uz.shape == (2, 2)
    assert f.uz[1, 1] == pytest.approx(-0.1) and f.uz[0, 0] == pytest.approx(-0.2)
    assert np.isnan(f.uz[0, 1]) and f.count.sum() == 3
    g = displacement_grid(x, z, x0, z0, (0, 1, 0, 1), 0.5, at="initial")
    assert g.uz[1, 0] == 0.0


def test_coordination():
    x, z, c = square_lattice(10, 10, 0.01, 1.0)
    n = x.size
    zc = coordination_number(c["i"], c["j"], n)
    assert zc == pytest.approx(2 * c["i"].size / n)
    cnt = contact_counts(c["i"], c["j"], n)
    assert cnt.max() == 4 and cnt.min() == 2
    # a dangling particle with one contact is a rattler; removing it removes its contact
    i = np.append(c["i"], 0)
    j = np.append(c["j"], n)
    z1 = coordination_number(i, j, n + 1, exclude_rattlers=True)
    assert z1 == pytest.approx(zc)
    alive = np.ones(n, bool)
    alive[0] = False
    za = coordination_number(c["i"], c["j"], n, alive=alive)
    assert za == pytest.approx((2 * c["i"].size - 4) / (n - 1))
    zw = coordination_number(c["i"], c["j"], n, wall_p=np.arange(10))
    assert zw == pytest.approx((2 * c["i"].size + 10) / n)


def test_kinetic_energy():
    ke = kinetic_energy([2.0, 1.0], [1.0, 0.0], [0.0, 2.0], inertia=[1.0, 1.0],
                        omega=[2.0, 0.0])
    assert ke.translational == pytest.approx(3.0) and ke.rotational == pytest.approx(2.0)
    assert ke.total == pytest.approx(5.0)
    with pytest.raises(ValueError, match="together"):
        kinetic_energy([1.0], [1.0], [1.0], inertia=[1.0])
