"""The frozen-packing inflow study's Richardson extrapolation (benchmarks/inflow_mesh.py)."""
import importlib.util
import math
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "inflow_mesh.py"


@pytest.fixture(scope="module")
def study():
    spec = importlib.util.spec_from_file_location("inflow_mesh", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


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
