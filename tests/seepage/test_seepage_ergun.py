"""The Ergun (Forchheimer) seepage law against its analytic column, and Darcy unchanged.

Ergun: i = q / K + beta q^2, beta = 1.75 (1 - n) / (g n^3 d_p); in a packed column of
uniform porosity under a head drop the Darcy flux is
q = (-1/K + sqrt(1/K^2 + 4 beta i)) / (2 beta).
"""
import math

import numpy as np
import pytest

from leakdem.config import load_profile
from leakdem.errors import ConfigError
from leakdem.seepage import SeepageCoupling, SeepageParamError, SeepageParams, kozeny_carman
from leakdem.seepage.darcy import DarcySolver, SeepageSolveError, load_fluid_mesh
from leakdem.seepage.flow_law import DarcyLaw, ErgunLaw, ergun_beta
from leakdem.seepage.mesh import BoxGeometry, build_mesh_file

G = 9.81
N, D_P = 0.30, 0.045         # uniform porosity and a coarse gravel (45 mm): K = 6.1 m/s
WIDTH, HEIGHT = 1.0, 2.0     # the column (m)
RTOL_COLUMN = 1e-3           # Ergun column flux against the analytic one


@pytest.fixture(scope="module")
def column(mesh_cache):
    return load_fluid_mesh(build_mesh_file(BoxGeometry(WIDTH, HEIGHT, 0.1), mesh_cache))


def column_solve(fl, drop, law):
    """Head ``drop`` (m) from top to bottom of the column under ``law``: (solver, K, K_eff,
    iterations)."""
    s = DarcySolver(fl, {"top": drop, "bottom": 0.0}, tolerance=1e-12)
    n = np.full(fl.n_cells, N)
    K = kozeny_carman(n, D_P, g=G)

    def cell_flux(K_eff):
        s.solve(K_eff)
        g = fl.cell_gradient(s.face_normal_gradient())
        return K_eff * np.hypot(g[:, 0], g[:, 1])

    K_eff, it = law.solve(K, n, D_P, G, cell_flux)
    return s, K, K_eff, it


def ergun_q(K, beta, i):
    return (-1.0 / K + math.sqrt(1.0 / K**2 + 4.0 * beta * i)) / (2.0 * beta)


def test_ergun_column_matches_the_analytic_flux(column):
    drop = 0.02                                   # i = 0.01
    i = drop / HEIGHT
    s, K, K_eff, it = column_solve(column, drop, ErgunLaw())
    K0, beta = float(K[0]), float(ergun_beta(N, D_P, G))
    q_exact = ergun_q(K0, beta, i)
    inertia = beta * K0 * q_exact                 # beta K q: the inertial term over the viscous one
    assert inertia > 1.0
    q_out = s.boundary_flux("bottom") / WIDTH     # outward through the bottom, m/s
    q_in = -s.boundary_flux("top") / WIDTH
    err = abs(q_out - q_exact) / q_exact
    print(f"Ergun column: beta K q = {inertia:.3g}, Darcy q = {K0 * i:.4g} m/s, Ergun q = "
          f"{q_exact:.4g} m/s, computed {q_out:.6g} m/s, relative error {err:.3g}, {it} solves")
    assert err < RTOL_COLUMN
    assert q_in == pytest.approx(q_out, rel=1e-9)
    assert 1 < it < 50
    # each cell's flux and K_eff are the analytic ones too
    g = column.cell_gradient(s.face_normal_gradient())
    assert np.allclose(K_eff * np.hypot(g[:, 0], g[:, 1]), q_exact, rtol=RTOL_COLUMN)
    assert np.allclose(K_eff, K0 / (1.0 + inertia), rtol=RTOL_COLUMN)


def test_ergun_is_darcy_at_a_tiny_gradient(column):
    drop = 1e-10                                  # beta K q about 2e-7
    _, K, K_darcy, it_d = column_solve(column, drop, DarcyLaw())
    s, _, K_eff, it = column_solve(column, drop, ErgunLaw(tolerance=1e-12))
    q_darcy = float(K[0]) * drop / HEIGHT
    assert ergun_beta(N, D_P, G) * K[0] * q_darcy < 1e-6
    assert it_d == 1 and it > 1                   # it did iterate, and still equals Darcy
    assert np.allclose(K_eff, K_darcy, rtol=1e-6, atol=0)
    assert s.boundary_flux("bottom") / WIDTH == pytest.approx(q_darcy, rel=1e-6)


def test_ergun_iteration_cap_raises_naming_the_cap(column):
    with pytest.raises(SeepageSolveError, match=r"ergun_max_iterations = 2 .*") as exc:
        column_solve(column, 0.02, ErgunLaw(max_iterations=2))
    assert "relative change of K_eff" in str(exc.value)


def test_law_darcy_is_bit_identical_to_the_default(mesh_cache, packing):
    x, z, r = packing
    kw = dict(h_far=0.2, h_defect=0.05)
    heads = []
    for p in (SeepageParams(**kw), SeepageParams(law="darcy", **kw)):
        c = SeepageCoupling(p, mesh_cache)
        fx, fz = c.update(x, z, r)
        heads.append((c.head.copy(), fx, fz, c.conductivity.copy()))
        assert c.last_law_iterations == 1
    assert SeepageParams(**kw).law == "darcy"
    for a, b in zip(*heads):
        assert np.array_equal(a, b)
    # and the code before the law: one solve with the Kozeny-Carman K of the bounded porosity
    p = SeepageParams(**kw)
    h_old = c.solver.solve(kozeny_carman(c.porosity, p.d_p, C0=p.C0, rho_w=p.rho_w, g=p.g, mu=p.mu))
    assert np.array_equal(h_old, heads[0][0])


@pytest.mark.parametrize("kw, key", [
    (dict(law="forchheimer"), "seepage.law"),
    (dict(ergun_tolerance=0.0), "seepage.ergun_tolerance"),
    (dict(ergun_tolerance=1.5), "seepage.ergun_tolerance"),
    (dict(ergun_tolerance=float("nan")), "seepage.ergun_tolerance"),
    (dict(ergun_max_iterations=0), "seepage.ergun_max_iterations"),
    (dict(law="ergun", grain_layers=((0.0, 1.0, 0.02),)), "seepage.law"),
])
def test_bad_law_settings_are_refused_by_name(kw, key):
    with pytest.raises(SeepageParamError, match=key):
        SeepageParams(**kw)


@pytest.mark.parametrize("seepage, key, value", [
    ({"law": "forchheimer"}, "seepage.law", "forchheimer"),
    ({"ergun_tolerance": 0.0}, "seepage.ergun_tolerance", 0.0),
    ({"ergun_max_iterations": 0}, "seepage.ergun_max_iterations", 0),
])
def test_bad_law_settings_are_refused_when_the_profile_loads(seepage, key, value):
    with pytest.raises(ConfigError) as exc:
        load_profile({"seepage": seepage})
    assert exc.value.key == key and exc.value.value == value


def test_ergun_law_reaches_the_seepage_params():
    _, run = load_profile({"seepage": {"law": "ergun", "ergun_tolerance": 1e-5}})
    p = run.case_seepage_params(next(iter(run.cases)))
    assert (p.law, p.ergun_tolerance, p.ergun_max_iterations) == ("ergun", 1e-5, 50)


def test_ergun_coupling_mass_balance(mesh_cache, packing):
    # The case box with its pipe: Ergun cuts the inflow (inertia at the opening) and what
    # enters through the water table still leaves through the opening.
    x, z, r = packing
    kw = dict(h_far=0.2, h_defect=0.05)
    darcy = SeepageCoupling(SeepageParams(**kw), mesh_cache)
    darcy.update(x, z, r)
    c = SeepageCoupling(SeepageParams(law="ergun", **kw), mesh_cache)
    c.update(x, z, r)
    f = c.boundary_fluxes()
    print(f"Ergun case: {c.last_law_iterations} solves, inflow {f['inflow_top']:.4g} m^2/s "
          f"(Darcy {darcy.boundary_fluxes()['inflow_top']:.4g}), imbalance {f['imbalance']:.2g}")
    assert abs(f["imbalance"]) < 1e-6
    assert 1 < c.last_law_iterations < 50
    assert np.all(c.conductivity <= darcy.conductivity)
    assert f["inflow_top"] < darcy.boundary_fluxes()["inflow_top"]
    # the stored conductivity is the one the fluxes were solved with
    q = np.hypot(*c.darcy_flux().T)
    beta = ergun_beta(c.porosity, c.params.d_p, c.params.g)
    K = kozeny_carman(c.porosity, c.params.d_p)
    assert np.allclose(c.conductivity, K / (1.0 + beta * K * q), rtol=1e-3)


def test_onset_flux_under_ergun_takes_ergun_s_onset(mesh_cache, packing):
    # The velocity inlet's flux is the onset head solution's under the run's own law: Ergun's
    # inertial term makes it smaller than Darcy's on the same packing, and that flux is held.
    x, z, r = packing
    kw = dict(gwl=4.0, h_far=0.2, h_defect=0.05, top_boundary="onset_flux", d_p=0.045)
    darcy = SeepageCoupling(SeepageParams(**kw), mesh_cache)
    ergun = SeepageCoupling(SeepageParams(law="ergun", **kw), mesh_cache)
    darcy.update(x, z, r)
    ergun.update(x, z, r)
    head = SeepageCoupling(SeepageParams(**{**kw, "top_boundary": "head"}, law="ergun"), mesh_cache)
    head.update(x, z, r)
    assert ergun.onset_flux < 0.8 * darcy.onset_flux
    q = head.boundary_fluxes()["inflow_top"]
    assert ergun.boundary_fluxes()["inflow_top"] == pytest.approx(q, rel=1e-6)
    assert ergun.onset_flux * ergun.top_length == pytest.approx(q, rel=1e-6)
