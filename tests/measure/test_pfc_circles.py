"""PFC-style measurement circles: the per-ball form is the grains' own stress, the total
form PFC's (the ball area's share of the whole circle), and a circle over a hole keeps its
whole area and reads low, as PFC's does."""
import numpy as np
import pytest

from leakdem.studies.pfc_circles import circle_grid_stress


def _square_lattice(d=0.02, extent=2.0):
    xs = np.arange(d / 2, extent, d)
    X, Z = np.meshgrid(xs, xs)
    return X.ravel(), Z.ravel(), np.full(X.size, d / 2)


def test_uniform_stress_per_ball_and_total():
    x, z, r = _square_lattice()
    s = np.full(x.size, 1.0e5)
    per, tot = circle_grid_stress(x, z, r, s, np.array([1.0]), np.array([1.0]), 0.5)
    assert per[0, 0] == pytest.approx(1.0e5, rel=1e-12)
    # A square lattice of touching disks fills pi/4 of the plane: the total form is that share
    # (the circle's discrete count of centres within 1 %).
    assert tot[0, 0] == pytest.approx(1.0e5 * np.pi / 4, rel=0.01)


def test_a_circle_over_a_hole_keeps_its_whole_area():
    x, z, r = _square_lattice()
    keep = np.hypot(x - 1.0, z - 1.0) > 0.3          # a hole of radius 0.3 m (a pipe)
    s = np.full(keep.sum(), 1.0e5)
    per, tot = circle_grid_stress(x[keep], z[keep], r[keep], s, np.array([1.0]), np.array([1.0]), 0.5)
    assert per[0, 0] == pytest.approx(1.0e5, rel=1e-12)
    assert tot[0, 0] == pytest.approx(1.0e5 * np.pi / 4 * (1 - 0.3 ** 2 / 0.5 ** 2), rel=0.02)


def test_an_empty_circle_is_nan():
    per, tot = circle_grid_stress(np.array([0.0]), np.array([0.0]), np.array([0.01]), np.array([1.0]),
                                  np.array([5.0]), np.array([5.0]), 0.5)
    assert np.isnan(per[0, 0]) and np.isnan(tot[0, 0])
