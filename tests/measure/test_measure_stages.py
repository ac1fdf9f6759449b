import numpy as np
import pytest

from leakdem.measure import (collapse_time, detect_stages, first_crossing, lead_time,
                             onset_time, settlement_rate, surge_summary, surge_time)

T0, T1, T2, T3 = 0.5, 1.0, 3.0, 4.0   # onset, slow settlement, collapse, stabilised
A_SLOW, A_FAST = 0.01, 0.1           # settlement rates (m/s)


def _series(dt=0.01, noise=0.0, plateau=True, seed=0):
    t = np.arange(0.0, 5.0 + dt / 2, dt)
    s = np.where(t < T1, 0.0, A_SLOW * (t - T1))
    s = np.where(t < T2, s, A_SLOW * (T2 - T1) + A_FAST * (t - T2))
    if plateau:
        s = np.minimum(s, A_SLOW * (T2 - T1) + A_FAST * (T3 - T2))
    s = s + noise * np.random.default_rng(seed).standard_normal(t.size)
    m = np.where(t < T0, 0.0, 2.0 * (t - T0) + 0.3)
    return t, s, m


def test_three_stages_recovered():
    t, s, m = _series()
    st = detect_stages(t, s, m, s_threshold=1e-4)
    assert st.t_onset == pytest.approx(T0, abs=0.011)
    assert st.t_slow == pytest.approx(T1 + 1e-4 / A_SLOW, abs=1e-9)
    assert st.t_collapse == pytest.approx(T2, abs=0.011)


def test_collapse_with_noise_and_smoothing():
    t, s, m = _series(noise=2e-4)
    tc = collapse_time(t, s, s_threshold=2e-3, smooth=9, min_samples=5)
    assert tc == pytest.approx(T2, abs=0.06)


def test_breakpoint_and_fraction():
    t, s, _ = _series(plateau=False)
    tb = collapse_time(t, s, t_slow=T1, method="breakpoint")
    assert tb == pytest.approx(T2, abs=0.011)
    t, s, _ = _series()
    tf = collapse_time(t, s, method="fraction", fraction=0.5)
    s_half = 0.5 * s[-1]
    assert tf == pytest.approx(T2 + (s_half - A_SLOW * (T2 - T1)) / A_FAST, abs=1e-9)


def test_no_event_gives_nan():
    t = np.linspace(0, 1, 11)
    z = np.zeros_like(t)
    assert np.isnan(onset_time(t, z))
    assert np.isnan(first_crossing(t, z, 0.1))
    assert np.isnan(collapse_time(t, z, s_threshold=0.1))
    assert first_crossing(t, z, 0.0) == 0.0


def test_rate():
    t = np.linspace(0, 1, 101)
    assert np.allclose(settlement_rate(t, 3 * t), 3.0)


def test_lead_time_and_surge():
    t = np.linspace(0, 10, 1001)
    sigma = 60e3 + np.clip(t - 2.0, 0, None) * 6e3        # +5 % at t = 2.5
    s = np.clip(t - 6.0, 0, None) * 0.01                  # 0.01 m at t = 7.0
    lt = lead_time(t, sigma, t, s, s_threshold=0.01, rise=0.05)
    assert lt.t_surge == pytest.approx(2.5) and lt.t_settle == pytest.approx(7.0)
    assert lt.lead == pytest.approx(4.5) and lt.baseline == 60e3
    ts, base = surge_time(t, sigma, rise=0.1, baseline=66e3)
    assert ts == pytest.approx(4.1)  # 66e3 * 1.1 = 72.6e3
    y = np.concatenate([np.linspace(64, 76, 50), np.linspace(76, 66, 51)[1:]])
    ss = surge_summary(np.arange(y.size), y, n_final=1)
    assert (ss.initial, ss.peak, ss.final) == (64, 76, 66) and ss.t_peak == 49


def test_bad_arguments():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="increasing"):
        first_crossing(t[::-1], t, 0.5)
    with pytest.raises(ValueError, match="method"):
        collapse_time(t, t, t_slow=0.1, method="jump")
    with pytest.raises(ValueError, match="factor"):
        collapse_time(t, t, t_slow=0.1, factor=0.5)
    with pytest.raises(ValueError, match="t_slow or s_threshold"):
        collapse_time(t, t)
    with pytest.raises(ValueError, match="rise"):
        surge_time(t, t, rise=-1)
