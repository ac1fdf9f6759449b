"""The seepage field at the highest gradients the cases can produce.

Paper geometry (8 m x 4 m, pipe D = 1 m centred at z = 1 m), water table at the top
(gwl = 4 m) and a 0.30 m opening: the largest head drop (gwl - z_def = 2.52 m) through a
narrow opening. The mesh is the default profile's (particle_scale 3: cells of 6.67 and 2
mean diameters, about 1,000 of them), the packing a jittered hexagonal fill of disks of
radius 18-27 mm, then emptied, thinned or over-packed where the gradients concentrate.

Laws checked on every field:

- finite: head, gradient, porosity, K, fluxes, forces;
- porosity clipped to [n_min, n_max] (raw values beyond on both sides are present);
- maximum principle: every cell head within the fixed heads [z_def, gwl], where
  z_def = zc + Rp cos(asin(W / 2 Rp)) is the opening's chord, 23 mm below the crown;
- mass balance: inflow through the water table = outflow through the opening to 1e-8
  (relative); no flow through walls and pipe;
- gradient bound: the scheme's face gradient is (h_2 - h_1) / d_12 between two centres
  (or a centre and a fixed-head face), so by the maximum principle
  |n.grad h|_f <= dH / d_12, dH = gwl - z_def; the cell gradient
  (1/A_P) sum_f (x_f - x_P) (n.grad h)_f L_f is therefore bounded by
  B_P = dH (1/A_P) sum_f |x_f - x_P| L_f / d_12,f. No mesh-free bound exists: at the
  ends of the opening (fixed head meets no-flow) the continuum gradient is singular
  (~ r^-1/2), so the bound is the mesh's;
- force bound: paper model |F| = V_p gamma_w |i| <= V_p gamma_w B_P of the host cell;
  buoyancy_drag |F - V_p gamma_w e_z| <= V_p gamma_w B_P / (1 - n_max): its drag factor
  1 / (1 - n) is largest in the emptiest cell allowed (10 at n_max = 0.9), not at n_min.
"""
from dataclasses import replace

import numpy as np
import pytest

from leakdem.config import RunConfig
from leakdem.config import seepage_params
from leakdem.seepage import SeepageCoupling, kozeny_carman
from leakdem.seepage.darcy import DarcySolver, SeepageSolveError

GAMMA_W = 1000.0 * 9.81


@pytest.fixture(scope="module")
def params():
    # The centre binning: its raw porosity overshoots both bounds in cells near a disk's
    # size, which is what these extremes exercise (the default kernel porosity is smooth:
    # tests/seepage/test_seepage_kernel.py).
    run = RunConfig.from_dict({"particles": {"particle_scale": 3.0}, "seepage": {"porosity_method": "centre"},
                               "cases": {"x": {"defect_width": 0.10, "gwl": 4.0}}})
    p = seepage_params(run, run.cases["x"], run.opening_width(run.cases["x"]))
    assert p.defect_width == pytest.approx(0.30) and p.gwl == 4.0 and p.width == 8.0
    return p


@pytest.fixture(scope="module")
def coupling(params, tmp_path_factory):
    return SeepageCoupling(params, tmp_path_factory.mktemp("mesh_extremes"))


@pytest.fixture(scope="module")
def packing():
    """Jittered hexagonal fill of the box outside the pipe, radii 18-27 mm (n about 0.18)."""
    rng = np.random.default_rng(7)
    d = 0.054
    rows = []
    for j, z in enumerate(np.arange(0.5 * d, 4.0, d * np.sqrt(3) / 2)):
        x = np.arange(0.5 * d + (j % 2) * 0.5 * d, 8.0, d)
        rows.append(np.stack([x, np.full_like(x, z)]))
    x, z = np.concatenate(rows, axis=1)
    keep = np.hypot(x - 4.0, z - 1.0) > 0.5 + 0.5 * d
    x, z = x[keep] + rng.uniform(-1e-3, 1e-3, keep.sum()), z[keep] + rng.uniform(-1e-3, 1e-3, keep.sum())
    return x, z, rng.uniform(0.018, 0.027, x.size)


def cell_bound(c, dH):
    """B_P of the module doc for every cell of ``c``'s mesh."""
    fl = c.fluid
    d12 = np.asarray(fl.mesh._cellDistances)
    s = np.zeros(fl.n_cells)
    for side in (0, 1):
        cell = fl.face_cells[:, side]
        f = np.nonzero(cell >= 0)[0]
        arm = np.hypot(*(fl.face_centres[f] - fl.cell_centres[cell[f]]).T)
        np.add.at(s, cell[f], arm * fl.face_lengths[f] / d12[f])
    return dH * s / fl.cell_areas


def scenario(name, c, x, z, r):
    """Particles (x, z, r, alive) for a named extreme."""
    alive = np.ones(x.size, bool)
    if name == "dense":
        return x, z, r, alive
    if name == "chimney":  # a cavity from the opening to 0.4 m below the water table
        return x, z, r, alive & ~((np.abs(x - 4.0) < 0.3) & (z > 1.4) & (z < 3.6))
    if name == "chimney_to_top":  # the cavity breaks through: free water down to the opening
        return x, z, r, alive & ~((np.abs(x - 4.0) < 0.3) & (z > 1.4))
    if name == "thin_top_layer":  # all but a 0.1 m crust gone: the whole drop across the crust
        return x, z, r, alive & ~((z > 1.3) & (z < 3.9))
    if name == "empty":  # no particle at all: every cell at n_max
        return x, z, r, ~alive
    if name == "near_empty":  # the chimney with one 2 mm grain per cell (raw n ~ 0.999)
        cc = c.cell_centres
        pick = (np.abs(cc[:, 0] - 4.0) < 0.25) & (cc[:, 1] > 1.45) & (cc[:, 1] < 3.5)
        xs, zs = cc[pick].T
        keep = ~((np.abs(x - 4.0) < 0.3) & (z > 1.4) & (z < 3.6))
        return (np.r_[x[keep], xs], np.r_[z[keep], zs], np.r_[r[keep], np.full(xs.size, 0.002)],
                np.ones(keep.sum() + xs.size, bool))
    if name == "over_packed":  # 5 cm disks in the small cells at the opening (raw n < 0)
        cc = c.cell_centres
        pick = np.hypot(cc[:, 0] - 4.0, cc[:, 1] - 1.5) < 0.3
        xs, zs = cc[pick].T
        return (np.r_[x, xs], np.r_[z, zs], np.r_[r, np.full(xs.size, 0.05)],
                np.ones(x.size + xs.size, bool))
    raise ValueError(name)


SCENARIOS = ["dense", "chimney", "chimney_to_top", "thin_top_layer", "empty", "near_empty", "over_packed"]


def check_field(c, fx, fz, x, z, r, alive):
    p = c.params
    dH = p.gwl - c.defect_elevation
    h, grad, n, K = c.head, c.hydraulic_gradient, c.porosity, c.conductivity
    fl = c.boundary_fluxes()
    for name, v in (("head", h), ("gradient", grad), ("porosity", n), ("K", K), ("fx", fx), ("fz", fz),
                    ("fluxes", np.array([fl[k] for k in ("inflow_top", "outflow_defect", "walls", "pipe")]))):
        assert np.all(np.isfinite(v)), name
    np.testing.assert_array_equal(n, np.clip(c.porosity_raw, p.n_min, p.n_max))
    assert K.max() <= kozeny_carman(p.n_max, p.d_p) and K.min() >= kozeny_carman(p.n_min, p.d_p)
    tol = 1e-9 * dH
    assert h.min() >= c.defect_elevation - tol and h.max() <= p.gwl + tol
    assert fl["inflow_top"] > 0 and abs(fl["imbalance"]) < 1e-8
    assert abs(fl["walls"]) < 1e-10 * fl["outflow_defect"] and abs(fl["pipe"]) < 1e-10 * fl["outflow_defect"]
    B = cell_bound(c, dH)
    i_mag = np.hypot(grad[:, 0], grad[:, 1])
    assert np.all(i_mag <= B)
    host = c.fluid.locator.locate(x, z)
    host = np.where(alive, host, -1)
    inside = host >= 0
    F = np.hypot(fx, fz)
    assert np.all(F[~inside] == 0.0)
    V = np.pi * r * r
    if p.force_model == "paper":
        assert np.all(F[inside] <= V[inside] * GAMMA_W * B[host[inside]])
        f_ratio = (F[inside] / (V[inside] * GAMMA_W * B[host[inside]])).max() if inside.any() else 0.0
    else:
        drag = np.hypot(fx, fz - V * GAMMA_W * inside)
        limit = V * GAMMA_W * np.where(inside, B[np.maximum(host, 0)], 0.0) / (1.0 - p.n_max)
        assert np.all(drag[inside] <= limit[inside])
        f_ratio = (drag[inside] / limit[inside]).max()
    return {"i_max": i_mag.max(), "bound_max": B.max(), "i_over_bound": (i_mag / B).max(),
            "F_over_bound": f_ratio, "imbalance": fl["imbalance"], "h_min_margin": h.min() - c.defect_elevation,
            "h_max_margin": p.gwl - h.max(), "n_raw": (c.porosity_raw.min(), c.porosity_raw.max())}


@pytest.mark.parametrize("name", SCENARIOS)
def test_highest_gradients_stay_bounded(coupling, packing, name):
    x, z, r, alive = scenario(name, coupling, *packing)
    fx, fz = coupling.update(x, z, r, alive)
    m = check_field(coupling, fx, fz, x, z, r, alive)
    print(name, {k: np.array2string(np.asarray(v), precision=4) for k, v in m.items()})
    lo, hi = m["n_raw"]
    if name == "dense":  # centre binning in cells near the size of a disk overshoots both bounds
        assert lo < coupling.params.n_min and hi > coupling.params.n_max
    if name in ("chimney", "empty", "near_empty"):
        assert coupling.porosity.max() == coupling.params.n_max
    if name == "near_empty":
        raw = coupling.porosity_raw
        assert np.any((raw > coupling.params.n_max) & (raw < 1.0))
    if name == "over_packed":
        assert lo < 0.0 and coupling.porosity.min() == coupling.params.n_min


def test_buoyancy_drag_force_bound(params, coupling, packing, tmp_path):
    c = SeepageCoupling(replace(params, force_model="buoyancy_drag"), coupling.cache_dir)
    x, z, r, alive = scenario("near_empty", c, *packing)
    fx, fz = c.update(x, z, r, alive)
    m = check_field(c, fx, fz, x, z, r, alive)
    print("buoyancy_drag near_empty", {k: np.array2string(np.asarray(v), precision=4) for k, v in m.items()})


def test_porosity_at_and_beyond_its_bounds(coupling):
    """Uniform K gives the same head whatever its value, so every cell at n_min, at n_max,
    or beyond either bound (clipped) yields one head field, and fluxes in the ratio of K."""
    p = coupling.params
    fl = coupling.fluid
    solver = DarcySolver(fl, {"top": p.gwl, "defect": coupling.defect_elevation}, tolerance=1e-10)
    heads, flows = {}, {}
    for label, n_raw in (("n_min", p.n_min), ("below", -3.0), ("n_max", p.n_max), ("above", 1.0)):
        n = np.clip(np.full(fl.n_cells, n_raw), p.n_min, p.n_max)
        heads[label] = solver.solve(kozeny_carman(n, p.d_p))
        flows[label] = solver.boundary_flux("defect")
        assert np.all(np.isfinite(heads[label]))
    for label in ("below", "n_max", "above"):
        np.testing.assert_allclose(heads[label], heads["n_min"], rtol=0, atol=1e-12 * p.gwl)
    ratio = kozeny_carman(p.n_max, p.d_p) / kozeny_carman(p.n_min, p.d_p)
    assert ratio == pytest.approx(0.9 ** 3 / 0.1 ** 2 / (0.1 ** 3 / 0.9 ** 2))  # 59,049
    assert flows["n_max"] / flows["n_min"] == pytest.approx(ratio, rel=1e-9)
    assert flows["above"] == flows["n_max"] and flows["below"] == flows["n_min"]


def test_wider_porosity_bounds_fail_loudly_or_stay_lawful(params, coupling, packing):
    """Bounds of 1e-3 and 0.999 make a K contrast of 1e15 beside the chimney: the solve may
    lose its tolerance, but then it says so; it never hands back a NaN or a head outside
    the fixed heads."""
    c = SeepageCoupling(replace(params, n_min=1e-3, n_max=0.999), coupling.cache_dir)
    x, z, r, alive = scenario("over_packed", c, *packing)
    alive &= ~((np.abs(x - 4.0) < 0.3) & (z > 1.4) & (z < 3.6))
    try:
        fx, fz = c.update(x, z, r, alive)
    except SeepageSolveError as exc:
        assert "did not converge" in str(exc)
    else:
        check_field(c, fx, fz, x, z, r, alive)
