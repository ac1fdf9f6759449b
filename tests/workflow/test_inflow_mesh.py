"""The frozen-packing inflow study's Richardson extrapolation (leakdem.studies.inflow_mesh)."""
import math
from pathlib import Path

import numpy as np
import pytest

@pytest.fixture(scope="module")
def study():
    from leakdem.studies import inflow_mesh
    return inflow_mesh


@pytest.mark.parametrize("p, c", [(1.0, 0.3), (2.0, -0.05), (0.6, 1.2)])
def test_richardson_recovers_order_and_limit(study, p, c):
    # q(h) = q_inf + c h^p on meshes halved twice: the law's own order and limit come back.
    h = [1.0, 0.5, 0.25]
    q_inf = 5.9
    p_obs, q_est = study.richardson(h, [q_inf + c * x ** p for x in h])
    assert p_obs == pytest.approx(p, rel=1e-9)
    assert q_est == pytest.approx(q_inf, rel=1e-12)


def test_richardson_refuses_what_does_not_converge(study):
    h = [1.0, 0.5, 0.25]
    assert all(math.isnan(v) for v in study.richardson(h, [6.0, 5.9, 6.1]))    # oscillates
    assert all(math.isnan(v) for v in study.richardson(h, [6.0, 5.9, 5.7]))    # differences grow
    assert all(math.isnan(v) for v in study.richardson([1.0, 0.5, 0.2], [6.0, 5.9, 5.85]))  # ratio not constant
    # order 0.2: below what the solve can show, so the differences are not extrapolated
    assert all(math.isnan(v) for v in study.richardson(h, [5.9 + 0.3 * x ** 0.2 for x in h]))


def test_jitter_measures_scatter_about_the_trend(study):
    t = np.arange(0.0, 4.0, 0.1)
    trend = 2.0 + 1.5 * t + 0.2 * t ** 2
    assert study.jitter(t, trend, 2.0) == pytest.approx(0.0, abs=1e-12)     # a smooth record has none
    wiggle = np.where(np.arange(t.size) % 2 == 0, 0.03, -0.03)
    # +-3 % alternating about the trend: the quadratic cannot follow it, so about 3 % comes back
    assert study.jitter(t, trend * (1.0 + wiggle), 2.0) == pytest.approx(0.03, rel=0.05)
    assert math.isnan(study.jitter(t[:5], trend[:5], 0.2))                   # too few samples


def test_snapshots_are_picked_by_time(study):
    snaps = [{"name": f"{k:02d}", "t": 0.5 * k - 2e-5} for k in range(5)]
    picked = study.pick_snapshots(snaps, ["0", "1.5", "1.7", "end"])
    assert picked["0"]["name"] == "00" and picked["1.5"]["name"] == "03"
    assert picked["1.7"] is None                      # none saved within the tolerance
    assert picked["end"]["name"] == "04"


class _Coupling:
    """A stand-in coupling whose inflow is its first solve's, held after (the onset-flux
    inlet's behaviour): a packing's own inflow is its mean radius times 1000."""

    n_cells = 10

    def __init__(self):
        self.held = None

    def update(self, x, z, r):
        self.last = float(np.mean(r)) * 1000 if self.held is None else self.held
        self.held = self.last

    def boundary_fluxes(self):
        return {"inflow_top": self.last, "outflow_defect": self.last, "imbalance": 0.0}


class _Run:
    path = Path("run.h5")

    def snapshots(self):
        return [{"t": 0.0, "name": "s0", "label": "onset"}, {"t": 3.0, "name": "s1", "label": "later"}]

    def snapshot(self, name, *keys):
        r = np.full(4, 0.001 if name == "s0" else 0.002)
        return {"x": np.zeros(4), "z": np.zeros(4), "r": r}

    def series(self, key):
        return np.array([0.0, 3.0]) if key == "t" else np.array([1.0, 1.0])


def test_under_the_onset_flux_inlet_each_packing_gets_its_own_solve(study):
    # One coupling for every snapshot holds the onset's inflow: the later packing reads 1.0.
    held = study.solve_artefact(_Run(), {1.0: _Coupling()}, [1.0], ["0", "3"])
    assert [r["inflow"] for r in held] == [1.0, 1.0]
    # A fresh coupling per solve reads each packing's own: 1.0, then 2.0.
    own = study.solve_artefact(_Run(), {1.0: _Coupling()}, [1.0], ["0", "3"], fresh=lambda f: _Coupling())
    assert [r["inflow"] for r in own] == pytest.approx([1.0, 2.0])
