import json
import subprocess
import sys

import numpy as np
import pytest

from leakdem.seepage import SeepageCoupling, SeepageParams
from leakdem.seepage.coupling import SeepageParamError


@pytest.fixture(scope="module")
def case(mesh_cache, packing):
    c = SeepageCoupling(SeepageParams(), mesh_cache)
    x, z, r = packing
    fx, fz = c.update(x, z, r, np.ones(x.size, bool), step=0)
    return c, fx, fz


def test_case_update_mass_balance_and_forces(case, packing):
    c, fx, fz = case
    x, z, r = packing
    f = c.boundary_fluxes()
    assert f["inflow_top"] > 0
    assert abs(f["imbalance"]) < 0.005
    # paper model: F = V_p gamma_w i with the host cell's i
    host = c.fluid.locator.locate(x, z)
    i = c.hydraulic_gradient[host]
    V = np.pi * r**2
    assert np.allclose(fx, V * 9810.0 * i[:, 0], rtol=1e-12, atol=0)
    assert np.allclose(fz, V * 9810.0 * i[:, 1], rtol=1e-12, atol=0)
    # above the defect the flow (and force) is downward, toward the opening
    above = (np.abs(x - 4.0) < 0.05) & (z > 1.55) & (z < 1.7)
    assert above.any() and np.all(fz[above] < 0)
    # porosity bounded; mean raw porosity near the packing's 2D porosity
    assert c.porosity.min() >= 0.1 and c.porosity.max() <= 0.9
    n_bulk = 1 - np.sum(V) / c.fluid.cell_areas.sum()
    assert abs(np.average(c.porosity_raw, weights=c.fluid.cell_areas) - n_bulk) < 1e-9


def test_zero_force_outside_mesh(case):
    c, _, _ = case
    x = np.array([4.0, 4.0, 1.0, 1.0])
    z = np.array([1.0, 4.5, 2.0, 2.0])      # in the pipe, above the box, inside x2
    r = np.full(4, 0.0075)
    alive = np.array([True, True, True, False])
    fx, fz = c.forces(x, z, r, alive)
    assert np.all(fx[[0, 1, 3]] == 0) and np.all(fz[[0, 1, 3]] == 0)
    assert fz[2] != 0


def test_buoyancy_drag_model(mesh_cache, packing):
    x, z, r = packing
    c = SeepageCoupling(SeepageParams(force_model="buoyancy_drag"), mesh_cache)
    fx, fz = c.update(x, z, r)
    host = c.fluid.locator.locate(x, z)
    i = c.hydraulic_gradient[host]
    w = np.pi * r**2 * 9810.0
    s = 1.0 / (1.0 - c.porosity[host])
    assert np.allclose(fx, w * i[:, 0] * s, rtol=1e-12)
    assert np.allclose(fz, w * (i[:, 1] * s + 1.0), rtol=1e-12)


def test_gwl_3_particles_above_water_table_get_nothing(mesh_cache):
    c = SeepageCoupling(SeepageParams(gwl=3.0, h_far=0.2, h_defect=0.05), mesh_cache)
    x = np.array([2.0, 2.0])
    z = np.array([2.5, 3.5])
    fx, fz = c.update(x, z, np.full(2, 0.0075))
    assert fz[1] == 0 and fx[1] == 0 and fz[0] != 0
    assert c.fluid.vertices[:, 1].max() == pytest.approx(3.0)


def test_should_update_schedule(mesh_cache, packing):
    x, z, r = packing
    c = SeepageCoupling(SeepageParams(coupling_interval=100, porosity_tol=0.05,
                                      porosity_check_interval=10), mesh_cache)
    assert c.should_update(0)
    c.update(x, z, r, step=0)
    assert not c.should_update(50)
    assert c.should_update(100)
    # remove a block of particles: porosity jumps, an early re-solve is due
    alive = ~((np.abs(x - 4.0) < 0.3) & (z > 1.5) & (z < 2.0))
    assert not c.should_update(15, x, z, r, alive)     # not a check step
    assert c.should_update(20, x, z, r, alive)
    assert not c.should_update(20, x, z, r, np.ones(x.size, bool))


INACTIVE_PROBE = r"""
import json, sys, numpy as np
from leakdem.seepage import SeepageCoupling, SeepageParams
out = []
for gwl in (0.0, -1.0, 1.5, 1.2):
    c = SeepageCoupling(SeepageParams(gwl=gwl), sys.argv[1])
    fx, fz = c.update(np.ones(3), np.ones(3), np.full(3, 0.01))
    out.append(dict(active=c.active, fluid=c.fluid is None, zero=bool(not fx.any() and not fz.any()),
                    again=c.should_update(10**6), fluxes=c.boundary_fluxes()["inflow_top"]))
print(json.dumps(dict(out=out, fipy="fipy" in sys.modules, gmsh="gmsh" in sys.modules)))
"""


def test_inactive_builds_no_mesh_and_imports_nothing(tmp_path):
    cache = tmp_path / "cache"
    res = subprocess.run([sys.executable, "-c", INACTIVE_PROBE, str(cache)],
                         capture_output=True, text=True, check=True)
    rep = json.loads(res.stdout.strip().splitlines()[-1])
    assert not rep["fipy"] and not rep["gmsh"]
    for o in rep["out"]:
        assert o == dict(active=False, fluid=True, zero=True, again=False, fluxes=0.0)
    assert not cache.exists() or not any(cache.iterdir())


@pytest.mark.parametrize("kw, words", [
    (dict(gwl=5.0), ["seepage.gwl = 5.0 m", "above the box height 4.0 m"]),
    (dict(gwl=1.51), ["seepage.gwl = 1.51 m", "thinner than h_defect"]),
    (dict(defect_width=1.2), ["seepage.defect_width = 1.2 m", "pipe diameter"]),
    (dict(n_min=0.5, n_max=0.4), ["seepage.n_min = 0.5", "0 < n_min < n_max < 1"]),
    (dict(porosity_method="voronoi"), ["seepage.porosity_method = 'voronoi'", "'centre', 'area'"]),
    (dict(force_model="drag"), ["seepage.force_model = 'drag'", "'buoyancy_drag'"]),
    (dict(coupling_interval=0), ["seepage.coupling_interval = 0 steps", "integer >= 1"]),
    (dict(xc=7.8), ["seepage.xc = 7.8 m", "outside the box"]),
    (dict(d_p=-1.0), ["seepage.d_p = -1.0", "> 0"]),
    (dict(h_defect=0.2), ["seepage.h_defect = 0.2 m", "h_far"]),
    (dict(mu=float("nan")), ["seepage.mu = nan", "finite"]),
    (dict(solver="gmres"), ["seepage.solver = 'gmres'", "'lu', 'cg-amg'"]),
])
def test_bad_params_name_the_key(kw, words):
    with pytest.raises(SeepageParamError) as e:
        SeepageParams(**kw)
    for w in words:
        assert w in str(e.value)


def test_flow_field_picture(case, tmp_path):
    from leakdem.seepage.plot import plot_flow_field
    c, _, _ = case
    out = plot_flow_field(c, tmp_path / "fig6.png")
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
