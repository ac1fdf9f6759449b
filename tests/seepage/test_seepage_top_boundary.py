"""The seepage top boundary (head, flux inlet, recharge) and the box mesh without a pipe.

Analytic checks: a 1D column under a flux inlet has the Darcy head gradient q / K in
each layer (series layers: the head is piecewise linear); on the case mesh the inflow
through the top equals the outflow through the opening to the solver's tolerance.
"""
import numpy as np
import pytest

from leakdem.seepage import SeepageCoupling, SeepageParamError, SeepageParams
from leakdem.seepage.darcy import DarcySolver, load_fluid_mesh
from leakdem.seepage.mesh import BoxGeometry, MeshGeometry, build_mesh_file, mesh_hash

Q = 2.0e-5              # Darcy flux into the top (m/s)
K_LOW, K_HIGH = 1e-4, 1e-3
Z_I = 0.7               # interface of the layered column (m)


@pytest.fixture(scope="module")
def column(mesh_cache):
    """A 1 m x 2 m column, cells of 5 cm, layers [0, 0.7] and [0.7, 2] as surfaces."""
    return load_fluid_mesh(build_mesh_file(BoxGeometry(1.0, 2.0, 0.05, (Z_I,)), mesh_cache))


def test_box_mesh_boundaries_and_layer_regions(column):
    fl = column
    L, b = fl.face_lengths, fl.boundary
    assert set(b) >= {"bottom", "top", "left", "right"}
    assert L[b["top"]].sum() == pytest.approx(1.0, rel=1e-12)
    assert L[b["bottom"]].sum() == pytest.approx(1.0, rel=1e-12)
    assert L[b["left"]].sum() == pytest.approx(2.0, rel=1e-12)
    assert L[b["right"]].sum() == pytest.approx(2.0, rel=1e-12)
    lo, hi = fl.regions["layer0"], fl.regions["layer1"]
    assert not (lo & hi).any() and (lo | hi).all()
    # The triangles conform to the interface: each layer's area is exact and no
    # triangle of a layer has a vertex on the other side of the interface.
    assert fl.cell_areas[lo].sum() == pytest.approx(Z_I, rel=1e-12)
    assert fl.cell_areas[hi].sum() == pytest.approx(2.0 - Z_I, rel=1e-12)
    vz = fl.vertices[fl.triangles, 1]
    assert vz[lo].max() <= Z_I + 1e-12 and vz[hi].min() >= Z_I - 1e-12
    assert fl.n_centroid_cells == 0


def test_box_geometry_refuses_bad_interfaces():
    for bad in [(0.0,), (2.0,), (1.2, 0.8), (0.5, 0.5)]:
        with pytest.raises(ValueError, match="interfaces"):
            BoxGeometry(1.0, 2.0, 0.05, bad)


def test_flux_inlet_column_gives_the_darcy_gradient(column):
    # Series layers under a flux inlet q at the top, h = 0 at the bottom: the head is
    # h = q z / K_low below the interface and rises at q / K_high above it.
    fl = column
    K = np.where(fl.regions["layer1"], K_HIGH, K_LOW)
    s = DarcySolver(fl, {"bottom": 0.0}, fixed_fluxes={"top": Q}, tolerance=1e-12)
    h = s.solve(K)
    zc = fl.cell_centres[:, 1]
    exact = np.where(zc < Z_I, Q / K_LOW * zc, Q / K_LOW * Z_I + Q / K_HIGH * (zc - Z_I))
    assert np.max(np.abs(h - exact)) < 1e-10 * exact.max()
    # The particles' gradient is q / K in every cell not touching the interface.
    grad = fl.cell_gradient(s.face_normal_gradient())
    away = np.abs(zc - Z_I) > 0.1
    want = np.where(zc < Z_I, Q / K_LOW, Q / K_HIGH)
    assert np.allclose(grad[away, 1], want[away], rtol=1e-8)
    assert np.allclose(grad[away, 0], 0.0, atol=1e-8 * Q / K_HIGH)
    # Mass balance: what enters at the top leaves at the bottom.
    assert -s.boundary_flux("top") == pytest.approx(Q * 1.0, rel=1e-12)
    assert s.boundary_flux("bottom") == pytest.approx(Q * 1.0, rel=1e-9)


def test_fixed_head_and_flux_on_one_boundary_refused(column):
    with pytest.raises(ValueError, match="both a fixed head and a fixed flux"):
        DarcySolver(column, {"top": 1.0}, fixed_fluxes={"top": Q})


@pytest.mark.parametrize("top, gwl", [("flux", 3.0), ("recharge", 1.0)])
def test_flux_top_mass_balance_on_the_case_mesh(mesh_cache, packing, top, gwl):
    # The case box with the pipe: inflow q * width through the top (the water table for
    # "flux", the ground surface for "recharge", even with the water table below the
    # crown) leaves through the opening; walls and pipe carry nothing.
    x, z, r = packing
    q = 1e-4
    p = SeepageParams(gwl=gwl, top_boundary=top, top_flux=q, h_far=0.2, h_defect=0.05)
    assert p.active
    c = SeepageCoupling(p, mesh_cache)
    assert c.z_top == (3.0 if top == "flux" else 4.0)
    c.update(x, z, r)
    f = c.boundary_fluxes()
    assert f["inflow_top"] == pytest.approx(q * 8.0, rel=1e-12)
    assert f["outflow_defect"] == pytest.approx(q * 8.0, rel=1e-8)
    assert abs(f["walls"]) < 1e-12 * q and abs(f["pipe"]) < 1e-12 * q


def test_flux_top_gradient_far_from_the_pipe_is_q_over_k(mesh_cache):
    # Uniform K: across any horizontal band above the pipe the mean vertical flux is the
    # inflow q (mass balance), so the band's mean gradient is q / K.
    q, n = 1e-4, 0.2
    p = SeepageParams(gwl=4.0, top_boundary="flux", top_flux=q, h_far=0.2, h_defect=0.05,
                      n_min=0.1, n_max=0.9)
    c = SeepageCoupling(p, mesh_cache)
    from leakdem.seepage.permeability import kozeny_carman
    K = kozeny_carman(np.full(c.n_cells, n), p.d_p)
    c.solver.solve(K)
    grad = c.fluid.cell_gradient(c.solver.face_normal_gradient())
    zc = c.cell_centres[:, 1]
    band = (zc > 3.5) & (zc < 3.9)
    a = c.fluid.cell_areas[band]
    mean = np.sum(grad[band, 1] * a) / a.sum()
    assert mean == pytest.approx(q / K[0], rel=0.02)


def test_head_top_is_the_default_and_unchanged(mesh_cache):
    p = SeepageParams()
    assert p.top_boundary == "head" and p.top_flux == 0.0 and p.z_top == 4.0
    assert p.conductivity_layers() == ()
    # The pipe mesh keeps its cache name (its hash, pinned before the box mesh existed).
    g = MeshGeometry(width=8.0, z_top=4.0, xc=4.0, zc=1.0, rp=0.5, defect_width=0.15,
                     h_far=0.1, h_defect=0.03, refine_radius=1.0)
    assert mesh_hash(g) == PIPE_MESH_HASH


# mesh_hash of the default case geometry, as computed by the revision before the box mesh.
PIPE_MESH_HASH = "6807f825ceb0fe5d"


@pytest.mark.parametrize("kw, what", [
    (dict(top_boundary="inlet"), "top_boundary"),
    (dict(top_boundary="flux", top_flux=0.0), "top_flux"),
    (dict(top_boundary="flux", top_flux=-1e-4), "top_flux"),
    (dict(top_boundary="recharge", top_flux=-1e-4), "top_flux"),
    (dict(top_boundary="head", top_flux=1e-4), "top_flux"),
])
def test_seepage_params_refuse_bad_top_boundary(kw, what):
    with pytest.raises(SeepageParamError, match=what):
        SeepageParams(**kw)


def test_box_mesh_hash_differs_from_pipe_mesh():
    a = BoxGeometry(1.0, 2.0, 0.05, (0.7,))
    b = BoxGeometry(1.0, 2.0, 0.05, (0.8,))
    assert mesh_hash(a) != mesh_hash(b) and a.n_layers == 2


def _cavity(x, z, r, xc=4.0, zc=1.5, rc=0.6):
    """The packing with a cavity above the opening (its grains gone): a pit's start."""
    keep = np.hypot(x - xc, z - zc) > rc
    return x[keep], z[keep], r[keep]


def test_onset_flux_takes_the_onset_heads_inflow_and_holds_it(mesh_cache, packing):
    # The first solve of onset_flux is the head problem's; from then on the inlet carries
    # that inflow whatever the packing does, where the fixed head's inflow grows as a
    # cavity opens above the defect.
    x, z, r = packing
    kw = dict(gwl=4.0, h_far=0.2, h_defect=0.05)
    head = SeepageCoupling(SeepageParams(**kw), mesh_cache)
    onset = SeepageCoupling(SeepageParams(top_boundary="onset_flux", **kw), mesh_cache)
    head.update(x, z, r)
    onset.update(x, z, r)
    q0 = head.boundary_fluxes()["inflow_top"]
    assert onset.onset_flux == pytest.approx(q0 / 8.0, rel=1e-10)
    assert onset.boundary_fluxes()["inflow_top"] == pytest.approx(q0, rel=1e-10)
    # The uniform inlet and the fixed head differ in where water enters, not how much.
    assert onset.boundary_fluxes()["outflow_defect"] == pytest.approx(q0, rel=1e-8)
    xc, zc, rc = _cavity(x, z, r)
    head.update(xc, zc, rc)
    onset.update(xc, zc, rc)
    assert head.boundary_fluxes()["inflow_top"] > 1.05 * q0
    assert onset.boundary_fluxes()["inflow_top"] == pytest.approx(q0, rel=1e-10)
    assert onset.boundary_fluxes()["outflow_defect"] == pytest.approx(q0, rel=1e-8)
    # The head the inlet needs falls as the ground above the opening opens up.
    assert onset.flow_regime()["top_head"] < 4.0
    assert head.flow_regime()["top_head"] == pytest.approx(4.0, abs=0.05)


def test_onset_flux_restarts_on_its_own_flux(mesh_cache, packing):
    x, z, r = packing
    kw = dict(gwl=4.0, h_far=0.2, h_defect=0.05, top_boundary="onset_flux")
    a = SeepageCoupling(SeepageParams(**kw), mesh_cache)
    a.update(x, z, r, step=0)
    xc, zc, rc = _cavity(x, z, r)
    b = SeepageCoupling(SeepageParams(**kw), mesh_cache)
    b.restore(a.state())
    a.update(xc, zc, rc, step=100)
    b.update(xc, zc, rc, step=100)
    assert b.onset_flux == a.onset_flux
    assert np.array_equal(a.head, b.head)


def test_flow_regime_reynolds_and_orifice_bound(mesh_cache, packing):
    # Re = rho |q| d_p / (mu (1 - n)) from the cell fluxes; the orifice bound from the head
    # drop between the water table and the opening.
    x, z, r = packing
    p = SeepageParams(gwl=4.0, h_far=0.2, h_defect=0.05)
    c = SeepageCoupling(p, mesh_cache)
    c.update(x, z, r)
    fr = c.flow_regime()
    q = np.hypot(*c.darcy_flux().T)
    re = p.rho_w * q * p.d_p / (p.mu * (1 - c.porosity))
    assert fr["re_mean"] == pytest.approx(np.average(re, weights=c.fluid.cell_areas), rel=1e-12)
    assert re.min() <= fr["re_mean"] <= re.max()
    W = c.fluid.face_lengths[c.fluid.boundary["defect"]].sum()
    bound = W * np.sqrt(2 * p.g * (4.0 - c.defect_elevation))
    assert fr["orifice_ratio"] == pytest.approx(c.boundary_fluxes()["inflow_top"] / bound, rel=1e-12)
    # The opening's flow is the defect's outflow per unit width: faster than the mean.
    assert fr["re_opening"] > fr["re_mean"] > 0
    off = SeepageCoupling(SeepageParams(gwl=0.0), mesh_cache).flow_regime()
    assert all(np.isnan(v) for v in off.values())


def test_onset_flux_refuses_a_flux_value():
    with pytest.raises(SeepageParamError, match="top_flux"):
        SeepageParams(top_boundary="onset_flux", top_flux=1e-4)
