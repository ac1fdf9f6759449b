import numpy as np
import pytest

from leakdem.seepage import kozeny_carman


def test_kozeny_carman_hand_calculation():
    # n = 0.4, d_p = 15 mm: Ss = 6/0.015 = 400 1/m,
    # K = (1/5)(1/400^2)(9810/1e-3)(0.064/0.36) = 2.18 m/s
    hand = 0.2 * (1.0 / 160000.0) * 9.81e6 * (0.4**3 / 0.6**2)
    assert kozeny_carman(0.4, 0.015) == pytest.approx(hand, rel=1e-12)
    assert hand == pytest.approx(2.18, rel=1e-3)


def test_kozeny_carman_scaling_and_bounds():
    n = np.array([0.16, 0.5])
    k = kozeny_carman(n, 0.015)
    # K scales with d_p^2 and with 1/C0
    assert np.allclose(kozeny_carman(n, 0.03), 4 * k, rtol=1e-12)
    assert np.allclose(kozeny_carman(n, 0.015, C0=10.0), 0.5 * k, rtol=1e-12)
    with pytest.raises(ValueError):
        kozeny_carman([0.0, 0.5], 0.015)
    with pytest.raises(ValueError):
        kozeny_carman([1.0], 0.015)
