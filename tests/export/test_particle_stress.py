"""Per-particle Love-Weber stress against closed-form cases and the cell average."""
import h5py
import numpy as np
import pytest

from leakdem.dem import Simulation
from leakdem.measure import particle_stress, stress_grid

R = 0.01
F = 3.0  # N/m
A = np.pi * R * R


def test_disk_squeezed_by_two_wall_forces():
    # Forces on the disk at (+-r, 0) push inwards: sxx = F 2r / A, compression positive.
    wall = ([0, 0], [R, -R], [0.0, 0.0], [-F, F], [0.0, 0.0])
    sxx, szz, sxz = particle_stress([0.0], [0.0], [R], [], [], [], [], [], [], wall=wall)
    assert sxx[0] == pytest.approx(F * 2 * R / A)
    assert szz[0] == 0.0 and sxz[0] == 0.0
    # Pulled instead of pushed: tension is negative.
    wall = ([0, 0], [R, -R], [0.0, 0.0], [F, -F], [0.0, 0.0])
    assert particle_stress([0.0], [0.0], [R], [], [], [], [], [], [], wall=wall)[0][0] == pytest.approx(-2 * F * R / A)


def test_vertical_squeeze_between_two_disks():
    # Three equal disks in a column, each pair overlapping at its midpoint; the contact
    # force acts on j (the upper disk) from i (the lower one), pushing them apart.
    x = np.zeros(3)
    z = np.array([0.0, 2 * R, 4 * R])
    r = np.full(3, R)
    i, j = [0, 1], [1, 2]
    cx, cz = [0.0, 0.0], [R, 3 * R]
    sxx, szz, sxz = particle_stress(x, z, r, i, j, cx, cz, [0.0, 0.0], [F, F])
    np.testing.assert_allclose(szz, [F * R / A, 2 * F * R / A, F * R / A])
    np.testing.assert_allclose(sxx, 0.0)
    np.testing.assert_allclose(sxz, 0.0)


def test_oblique_contact_gives_symmetric_shear():
    # A diagonal squeeze at 45 degrees: sxx = szz = sxz = F r / A.
    c = R / np.sqrt(2.0)
    fc = F / np.sqrt(2.0)
    wall = ([0, 0], [c, -c], [c, -c], [-fc, fc], [-fc, fc])
    sxx, szz, sxz = particle_stress([0.0], [0.0], [R], [], [], [], [], [], [], wall=wall)
    assert sxx[0] == pytest.approx(F * R / A)
    assert szz[0] == pytest.approx(F * R / A)
    assert sxz[0] == pytest.approx(F * R / A)


def test_particle_stress_sums_to_the_cell_sum(artefacts):
    """sum_p A_p sigma_p = sum_c f (x) l over the same particle-particle contacts."""
    _, bed, _, _ = artefacts
    with h5py.File(bed) as f:
        sim = Simulation.read_state(f["state"])
    p, c = sim.p, sim.contacts()
    sxx, szz, sxz = particle_stress(p.x, p.z, p.r, c.i, c.j, c.cx, c.cz, c.fx, c.fz)
    area = np.pi * p.r ** 2
    big = (-1.0, 10.0, -1.0, 10.0)  # one cell holding every contact
    cell = stress_grid(c.cx, c.cz, c.fx, c.fz, c.lx, c.lz, big, 11.0)
    a_cell = cell.grid.dx * cell.grid.dz
    assert (area * szz).sum() == pytest.approx(cell.szz[0, 0] * a_cell, rel=1e-10)
    assert (area * sxx).sum() == pytest.approx(cell.sxx[0, 0] * a_cell, rel=1e-10)
    assert (area * sxz).sum() == pytest.approx(cell.sxz[0, 0] * a_cell, rel=1e-10)
    assert np.median(szz[p.alive]) > 0  # a bed under gravity is in compression


def test_bad_indices_are_refused():
    with pytest.raises(ValueError, match="indices"):
        particle_stress([0.0], [0.0], [R], [0], [1], [0.0], [0.0], [1.0], [0.0])
    with pytest.raises(ValueError, match="wall"):
        particle_stress([0.0], [0.0], [R], [], [], [], [], [], [], wall=([0], [0.0]))
