"""Darcy solver against analytic heads (uniform K) and mass balance."""
import numpy as np
import pytest

from leakdem.seepage.darcy import DarcySolver, SeepageSolveError, load_fluid_mesh
from leakdem.seepage.mesh import MeshGeometry, build_mesh_file


def box_geometry(h, h_defect=None, width=4.0, z_top=2.0, xc=2.0, zc=1.0, rp=0.5):
    return MeshGeometry(width=width, z_top=z_top, xc=xc, zc=zc, rp=rp,
                        defect_width=0.15, h_far=h, h_defect=h_defect or h,
                        refine_radius=1.0)


@pytest.fixture(scope="module")
def meshes(mesh_cache):
    return {h: load_fluid_mesh(build_mesh_file(box_geometry(h), mesh_cache))
            for h in (0.2, 0.1, 0.05)}


def test_linear_head_between_two_fixed_heads(mesh_cache):
    # Uniform K, h = 3 on the top (z = 2), h = 1 on the bottom, no flow on the
    # side walls; the pipe and defect carry the same linear head, so the exact
    # solution is h = 1 + z everywhere.  Graded mesh (refined at the defect).
    fl = load_fluid_mesh(build_mesh_file(box_geometry(0.15, 0.04), mesh_cache))
    fc = fl.face_centres
    exact_f = 1.0 + fc[:, 1]
    # the bottom is part of "walls": register it as a boundary of its own
    fl.boundary["bottom"] = fl.boundary["walls"] & (fc[:, 1] < 1e-9)
    s = DarcySolver(fl, {"top": 3.0, "bottom": 1.0, "pipe": exact_f, "defect": exact_f},
                    tolerance=1e-12)
    h = s.solve(np.full(fl.n_cells, 2.5e-3))
    assert fl.n_centroid_cells == 0
    assert np.max(np.abs(h - (1.0 + fl.cell_centres[:, 1]))) < 1e-10
    # the flux-reconstructed cell gradient is exact for a linear head
    grad = fl.cell_gradient(s.face_normal_gradient())
    assert np.allclose(grad, [0.0, 1.0], atol=1e-9)


def potential_flow(x, z, xc=2.0, zc=1.0, a=0.5, i0=1.0):
    """Uniform gradient i0 in +x past a no-flow cylinder of radius a."""
    X, Z = x - xc, z - zc
    return -i0 * X * (1.0 + a * a / (X * X + Z * Z))


def test_potential_flow_around_no_flow_pipe(meshes):
    # Analytic head imposed on the whole outer box, the pipe circle no-flow:
    # the exact solution of the discrete problem's continuum limit is the
    # potential-flow head.  Error relative to the head range (4 m).
    errs = {}
    for hsize, fl in meshes.items():
        fc = fl.face_centres
        ex_f = potential_flow(fc[:, 0], fc[:, 1])
        s = DarcySolver(fl, {"top": ex_f, "walls": ex_f}, tolerance=1e-12)
        h = s.solve(np.ones(fl.n_cells))
        e = h - potential_flow(*fl.cell_centres.T)
        A = fl.cell_areas
        errs[hsize] = (np.sqrt(np.sum(A * e * e) / A.sum()), np.abs(e).max())
    head_range = 4.0
    for hsize, (l2, mx) in errs.items():
        assert mx / head_range < 0.02, (hsize, mx)
    l2 = np.array([errs[h][0] for h in (0.2, 0.1, 0.05)])
    order = np.log2(l2[:-1] / l2[1:])
    print("potential flow L2 errors", l2, "orders", order,
          "max rel", [errs[h][1] / head_range for h in (0.2, 0.1, 0.05)])
    assert np.all(order > 1.7), order


def test_potential_flow_gradient_at_particles(meshes):
    # The cell gradient (what the particles feel) against the analytic one,
    # away from the pipe wall by one cell: first-order accurate, a few %.
    fl = meshes[0.05]
    fc = fl.face_centres
    ex_f = potential_flow(fc[:, 0], fc[:, 1])
    s = DarcySolver(fl, {"top": ex_f, "walls": ex_f}, tolerance=1e-12)
    s.solve(np.ones(fl.n_cells))
    g = fl.cell_gradient(s.face_normal_gradient())
    x, z = fl.cell_centres.T
    X, Z = x - 2.0, z - 1.0
    r2 = X * X + Z * Z
    gx = -(1.0 + 0.25 * (Z * Z - X * X) / r2**2)
    gz = -(-0.25 * 2 * X * Z / r2**2)
    err = np.hypot(g[:, 0] - gx, g[:, 1] - gz)
    # the peak |grad h| is 2 i0 at the cylinder flanks
    print("gradient error: mean", err.mean(), "p99", np.percentile(err, 99))
    assert np.percentile(err, 99) < 0.05 * 2.0
    assert np.mean(err) < 0.01


def test_mass_balance_real_case_heterogeneous(mesh_cache):
    from leakdem.seepage import kozeny_carman
    g = MeshGeometry(width=8.0, z_top=4.0, xc=4.0, zc=1.0, rp=0.5, defect_width=0.15,
                     h_far=0.1, h_defect=0.03, refine_radius=1.0)
    fl = load_fluid_mesh(build_mesh_file(g, mesh_cache))
    n = np.random.default_rng(3).uniform(0.1, 0.9, fl.n_cells)
    K = kozeny_carman(n, 0.015)
    for solver in ("lu", "cg-amg"):
        s = DarcySolver(fl, {"top": 4.0, "defect": g.defect_elevation},
                        solver=solver, tolerance=1e-10)
        h = s.solve(K)
        qin = -s.boundary_flux("top")
        qout = s.boundary_flux("defect")
        assert qin > 0 and qout > 0
        imbalance = abs(qin - qout) / qout
        print(solver, "inflow", qin, "outflow", qout, "imbalance", imbalance)
        assert imbalance < 0.005
        assert abs(s.boundary_flux("walls")) < 1e-12 * qout
        assert abs(s.boundary_flux("pipe")) < 1e-12 * qout
        # maximum principle: heads between the two fixed heads
        assert h.min() >= g.defect_elevation - 1e-9 and h.max() <= 4.0 + 1e-9


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_failed_solve_raises(meshes):
    fl = meshes[0.1]
    s = DarcySolver(fl, {"top": 1.0, "defect": 0.0}, solver="cg-amg",
                    tolerance=1e-14, max_iterations=1)
    K = np.exp(np.random.default_rng(0).normal(0, 3, fl.n_cells))
    with pytest.raises(SeepageSolveError, match="did not converge"):
        s.solve(K)
