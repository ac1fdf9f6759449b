import numpy as np
import pytest

from lattices import square_lattice
from leakdem.measure import (angle_histogram, contact_angles, fabric_change, fabric_tensor,
                             retention, sector_bins, sector_means)


def test_angles_range():
    th = contact_angles([1, 0, -1, 0, 1, 1], [0, 1, 0, -1, -1e-18, -1])
    assert np.allclose(th, [0, 90, 180, 270, 0, 315])
    assert np.all((th >= 0) & (th < 360))


def test_sector_bins_are_15_deg_sectors():
    _, edges = angle_histogram([1.0], [0.0])
    h = sector_bins(edges, (0, 180), 15)
    v = sector_bins(edges, (90, 270), 15)
    assert h.sum() == 12 and v.sum() == 12 and not (h & v).any()
    lo = edges[:-1][h]
    assert set(lo) == {0, 5, 10, 345, 350, 355, 180, 185, 190, 165, 170, 175}
    _, edc = angle_histogram([1.0], [0.0], centred=True)
    assert sector_bins(edc, (0, 180), 15).sum() == 14


def test_symmetric_counting():
    n, edges = angle_histogram([1.0, 0.0], [0.0, 1.0])
    assert n.sum() == 4 and n[0] == 1 and n[36] == 1 and n[18] == 1 and n[54] == 1
    n1, _ = angle_histogram([1.0, 0.0], [0.0, 1.0], symmetric=False)
    assert n1.sum() == 2


def test_uniform_fabric_scaled():
    th = np.radians(0.25 + 0.5 * np.arange(720))
    nx, nz = np.cos(th), np.sin(th)
    fc = fabric_change(nx[::2], nz[::2], nx, nz)
    assert np.allclose(fc.R, 0.5)
    assert fc.R_H == pytest.approx(fc.R_V) and fc.delta_HV == pytest.approx(0.0)
    same = fabric_change(nx, nz, nx, nz)
    assert same.R_H == same.R_V == 1.0


def test_rotated_lattices_isotropic_tensor():
    angs = np.radians(np.arange(0, 90, 0.5))
    nx = np.concatenate([np.cos(angs), -np.sin(angs)])
    nz = np.concatenate([np.sin(angs), np.cos(angs)])
    phi, a, _ = fabric_tensor(nx, nz)
    assert np.allclose(phi, 0.5 * np.eye(2), atol=1e-12) and a < 1e-12
    phi, a, th = fabric_tensor([0.0, 0.0, 1.0], [1.0, 1.0, 0.0])
    assert th == pytest.approx(90.0) and a == pytest.approx(2 / 3)


def test_remove_horizontal_contacts():
    x, z, c = square_lattice(20, 20, 0.01, 1.0)
    keep = c["nz"] != 0.0   # only vertical contacts survive
    fc = fabric_change(c["nx"][keep], c["nz"][keep], c["nx"], c["nz"])
    assert fc.R_H == 0.0 and fc.R_V == 1.0 and fc.delta_HV == 1.0
    # bins without reference contacts are NaN, not 0 or inf
    assert np.isnan(fc.R).sum() == 72 - 4


def test_region_and_pooled():
    x, z, c = square_lattice(20, 20, 0.01, 1.0)
    region = (0.0, 0.2, 0.0, 0.2)
    n, _ = angle_histogram(c["nx"], c["nz"], cx=c["cx"], cz=c["cz"], region=region)
    inside = (c["cx"] < 0.2) & (c["cz"] < 0.2)
    assert n.sum() == 2 * inside.sum()
    R = retention([1, 2, 0], [2, 0, 0])
    assert R[0] == 0.5 and np.isnan(R[1:]).all()
    _, edges = angle_histogram([1.0], [0.0], bin_width=120)
    rh, rv, d = sector_means(np.array([1.0, 1.0, 1.0]), edges, half_width=60, how="pooled",
                             counts=[1, 1, 1], counts0=[2, 2, 2])
    assert rh == 0.5


def test_bad_arguments():
    with pytest.raises(ValueError, match="bin_width"):
        angle_histogram([1.0], [0.0], bin_width=7)
    with pytest.raises(ValueError, match="region"):
        angle_histogram([1.0], [0.0], region=(0, 1, 0, 1))
    with pytest.raises(ValueError, match="how"):
        sector_means(np.ones(72), np.arange(73) * 5.0, how="median")
    with pytest.raises(ValueError, match="nz"):
        contact_angles([1.0, 0.0], [0.0])
