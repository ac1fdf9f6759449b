import numpy as np
import pytest

from leakdem.measure import (flank_angles, fit_line_tls, pit_metrics, settlement_profile,
                             surface_profile)

R = 0.0075          # disk radius (m)
D = 2 * R


def _bed(surface, x_range=(0.0, 8.0), zmin=2.0):
    """Square-packed disks filling everything below z = surface(x)."""
    xs = np.arange(x_range[0] + R, x_range[1], D)
    zs = np.arange(zmin + R, 4.0, D)
    X, Z = np.meshgrid(xs, zs)
    keep = Z + R <= surface(X) + 1e-12
    return X[keep], Z[keep], np.full(keep.sum(), R)


def test_flat_bed():
    x, z, r = _bed(lambda X: np.full_like(X, 4.0))
    xc, h = surface_profile(x, z, r, x_range=(0, 8), bin_width=2 * D)
    assert np.all(np.isfinite(h)) and np.ptp(h) < 1e-12
    sp = settlement_profile(x, z, x, z, r, x_range=(0, 8), bin_width=2 * D)
    assert np.allclose(sp.s, 0.0)
    pm = pit_metrics(sp.x, sp.s, threshold=D)
    assert pm.width == 0.0 and pm.s_max == 0.0


@pytest.mark.parametrize("angle", [30.0, 38.0])
def test_v_pit_angle(angle):
    depth, xa = 1.0, 4.0
    tan = np.tan(np.radians(angle))
    surf = lambda X: 4.0 - np.clip(depth - np.abs(X - xa) * tan, 0, None)  # noqa: E731
    x0, z0, r0 = _bed(lambda X: np.full_like(X, 4.0))
    x, z, r = _bed(surf)
    xc, h = surface_profile(x, z, r, x_range=(0, 8), bin_width=2 * D)
    fl = flank_angles(xc, h, h_ref=4.0)
    assert fl.left.angle == pytest.approx(angle, abs=1.0)
    assert fl.right.angle == pytest.approx(angle, abs=1.0)
    assert fl.angle_mean == pytest.approx(angle, abs=1.0)
    assert fl.left.slope < 0 < fl.right.slope
    assert fl.left.rms < 2 * D and fl.left.n > 10
    # default rim = highest surface per side gives the same answer here
    assert flank_angles(xc, h).angle_mean == pytest.approx(angle, abs=1.0)
    # pit width at a settlement threshold of one diameter
    _, h0 = surface_profile(x0, z0, r0, x_range=(0, 8), bin_width=2 * D)
    pm = pit_metrics(xc, h0 - h, threshold=D)
    expect_w = 2 * (depth - D) / tan
    assert pm.width == pytest.approx(expect_w, abs=3 * D)
    assert pm.x_max == pytest.approx(xa, abs=2 * D)
    assert pm.depth == pytest.approx(depth, abs=2 * D)
    assert pm.area == pytest.approx(depth ** 2 / tan, rel=0.05)


def test_top_k_and_empty_bins():
    x = np.array([0.1, 0.1, 0.1, 0.9])
    z = np.array([1.0, 2.0, 3.0, 1.0])
    r = np.full(4, 0.1)
    xc, h = surface_profile(x, z, r, x_range=(0, 1), bin_width=0.25, top_k=2)
    assert h[0] == pytest.approx(2.6) and np.isnan(h[1]) and h[3] == pytest.approx(1.1)
    xc, h = surface_profile(x, z, r, x_range=(0, 1), bin_width=0.25,
                            alive=np.array([True, True, False, True]))
    assert h[0] == pytest.approx(2.1)


def test_pit_metrics_fraction():
    x = np.linspace(0, 8, 81)
    s = np.clip(1 - np.abs(x - 4) / 2, 0, None)
    pm = pit_metrics(x, s, fraction=0.5)
    assert pm.x_left == pytest.approx(3.0) and pm.x_right == pytest.approx(5.0)
    assert pm.width == pytest.approx(2.0)


def test_tls_steep_line():
    zz = np.linspace(0, 1, 20)
    ang, slope, icpt, rms = fit_line_tls(np.full(20, 2.0), zz)
    assert ang == pytest.approx(90.0) and rms < 1e-12


def test_bad_arguments():
    with pytest.raises(ValueError, match="bin_width"):
        surface_profile([0.0], [0.0], [0.1], x_range=(0, 1), bin_width=0)
    with pytest.raises(ValueError, match="x_range"):
        surface_profile([0.0], [0.0], [0.1], x_range=(1, 0), bin_width=0.1)
    with pytest.raises(ValueError, match="threshold or fraction"):
        pit_metrics([0.0, 1.0], [0.0, 1.0], threshold=0.1, fraction=0.1)
    with pytest.raises(ValueError, match="lo"):
        flank_angles([0.0, 1.0], [1.0, 0.0], lo=0.9, hi=0.5)
    with pytest.raises(ValueError, match="top_k"):
        surface_profile([0.0], [0.0], [0.1], x_range=(0, 1), bin_width=0.1, top_k=0)


def test_pit_outline():
    from leakdem.measure import pit_outline
    x = np.linspace(0, 8, 81)
    h = 4 - np.clip(1 - np.abs(x - 4) / 2, 0, None)
    pm = pit_metrics(x, 4 - h, fraction=0.5)
    xo, ho = pit_outline(x, h, pm.x_left, pm.x_right)
    assert xo[0] == pytest.approx(3.0) and xo[-1] == pytest.approx(5.0) and ho.min() == 3.0
    assert pit_outline(x, h, np.nan, 1.0)[0].size == 0
