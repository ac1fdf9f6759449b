"""Kernel porosity: conserved, uniform on any mesh, close to its quadrature limit, fast."""
import time

import numpy as np
import pytest

from leakdem.seepage import SeepageCoupling, SeepageParams
from leakdem.seepage.darcy import load_fluid_mesh
from leakdem.seepage.kernel import KernelSolidFraction
from leakdem.seepage.mesh import build_mesh_file
from leakdem.seepage.porosity import cell_porosity

D = 0.015  # mean diameter of the default disks (m)
PIPE = (4.0, 1.0, 0.5)


@pytest.fixture(scope="module")
def case_meshes(mesh_cache):
    """The case box at mesh factors 2, 1, 0.5 and 0.25 of the default cell sizes."""
    out = {}
    for f in (2.0, 1.0, 0.5, 0.25):
        p = SeepageParams(h_far=0.10 * f, h_defect=0.03 * f)
        out[f] = load_fluid_mesh(build_mesh_file(p.mesh_geometry(), mesh_cache))
    return out


def square_lattice(r=0.007, nx=516, width=8.0, height=4.0):
    """Equal disks on a square lattice whose mirror images at the box walls continue it."""
    a = width / nx
    nz = int(round(height / a))
    X, Z = np.meshgrid((np.arange(nx) + 0.5) * a, (np.arange(nz) + 0.5) * a)
    x, z = X.ravel(), Z.ravel()
    keep = np.hypot(x - PIPE[0], z - PIPE[1]) > PIPE[2] + r
    return x[keep], z[keep], np.full(keep.sum(), r), 1.0 - np.pi * r * r / (a * a)


def wall_distance(fl):
    c = fl.cell_centres
    return (np.minimum.reduce([c[:, 0], 8.0 - c[:, 0], c[:, 1], 4.0 - c[:, 1]]),
            np.hypot(c[:, 0] - PIPE[0], c[:, 1] - PIPE[1]) - PIPE[2])


def test_solid_area_conserved_to_round_off(case_meshes, packing):
    # Particles everywhere, including against the walls, the pipe and the water table,
    # some outside the mesh (above it, inside the pipe): every particle whose centre is in
    # the mesh puts exactly its area into it, the others nothing.
    x, z, r = packing
    rng = np.random.default_rng(3)
    ang = rng.uniform(0, 2 * np.pi, 400)
    rho = PIPE[2] + rng.uniform(-0.02, 0.03, 400)
    x = np.concatenate([x, PIPE[0] + rho * np.cos(ang), rng.uniform(0, 8, 200),
                        rng.uniform(0, 0.01, 100)])
    z = np.concatenate([z, PIPE[1] + rho * np.sin(ang), rng.uniform(3.99, 4.05, 200),
                        rng.uniform(0, 4, 100)])
    r = np.concatenate([r, rng.uniform(0.006, 0.009, 700)])
    for f, fl in case_meshes.items():
        for kd in ((2.0, 8.0) if f in (1.0, 0.25) else (4.0,)):
            k = KernelSolidFraction(fl.vertices, fl.triangles, kd * D, pipe=PIPE)
            host = fl.locator.locate(x, z)
            solid = k.solid_area(x, z, r, host)
            want = np.sum(np.pi * r[host >= 0] ** 2)
            assert (host < 0).sum() > 100
            assert np.all(solid >= 0)
            assert abs(solid.sum() / want - 1) < 1e-12, (f, kd)


@pytest.mark.parametrize("kd", [4.0, 8.0])
def test_uniform_packing_uniform_porosity_on_any_mesh(case_meshes, kd):
    # A square lattice (porosity 0.36) on meshes from 2 to 0.25 times the default cell
    # sizes (cells of 13 to 0.5 diameters): every cell lying wholly farther than one kernel
    # width from the pipe, the box walls and the water table included (mirrored exactly),
    # is within 0.01 of the lattice value (measured: 0.005 at most); the binned centre
    # method is not, on the fine meshes.
    x, z, r, n0 = square_lattice()
    for f, fl in case_meshes.items():
        k = KernelSolidFraction(fl.vertices, fl.triangles, kd * D, pipe=PIPE)
        n, _ = cell_porosity(fl.locator, fl.cell_areas, x, z, r, method="kernel", kernel=k)
        _, pipe = wall_distance(fl)
        away = pipe > kd * D + np.sqrt(2.0 * fl.cell_areas)
        assert np.max(np.abs(n[away] - n0)) < 0.01, (f, np.max(np.abs(n[away] - n0)))
        if f <= 0.5:
            nc, _ = cell_porosity(fl.locator, fl.cell_areas, x, z, r, method="centre")
            assert np.max(np.abs(nc[away] - n0)) > 0.1


def test_near_continuum_uniform_up_to_the_pipe(mesh_cache):
    # Many small disks (a near-continuum of solid fraction 0.50) around the pipe: the
    # image particles across the pipe wall keep the field uniform up to it.  Measured:
    # mean error under 0.002 within half a kernel width of the wall; the largest, 0.04, in
    # the crown cell (0.013 m) where the lattice's own cut by the circle is not uniform.
    p = SeepageParams(width=2.0, height=2.0, gwl=2.0, xc=1.0, zc=1.0, rp=0.5,
                      h_far=0.05, h_defect=0.015)
    fl = load_fluid_mesh(build_mesh_file(p.mesh_geometry(), mesh_cache))
    a, r = 2.0 / 666, 0.0012
    g = (np.arange(666) + 0.5) * a
    X, Z = np.meshgrid(g, g)
    x, z = X.ravel(), Z.ravel()
    keep = np.hypot(x - 1, z - 1) > 0.5
    x, z = x[keep], z[keep]
    n0 = 1 - np.pi * r * r / (a * a)
    rho = np.hypot(fl.cell_centres[:, 0] - 1, fl.cell_centres[:, 1] - 1) - 0.5
    for kd in (4.0, 8.0):
        k = KernelSolidFraction(fl.vertices, fl.triangles, kd * D, pipe=(1.0, 1.0, 0.5))
        host = fl.locator.locate(x, z)
        n = 1 - k.solid_area(x, z, np.full(x.size, r), host) / fl.cell_areas
        near = rho < 0.5 * kd * D
        assert abs(np.mean(n[near] - n0)) < 0.005
        assert np.max(np.abs(n - n0)) < 0.05


def test_quadrature_error_against_a_finer_grid(mesh_cache, hex_fill):
    # The one approximation: the field taken uniform within an auxiliary-grid rectangle
    # (b/4).  Against rectangles 4x finer (b/16) the cell solid fraction of the jittered
    # packing differs by at most 0.011 on cells of the default sizes and 0.05 on cells of
    # a quarter of them (99 % of cells within 0.003 and 0.009; measured on the case box
    # with kernels of 4 and 8 diameters).  Checked here on a 2 m box around the pipe,
    # where the fine cells at the defect weigh more: measured 0.010 / 0.039 at most,
    # 0.006 / 0.014 for 99 % of cells.
    x, z, r = hex_fill(width=2.0, height=2.0, xc=1.0, zc=1.0, rp=0.5)
    for f, tol, tol99 in ((1.0, 0.02, 0.01), (0.25, 0.07, 0.015)):
        p = SeepageParams(width=2.0, height=2.0, gwl=2.0, xc=1.0, zc=1.0, rp=0.5,
                          h_far=0.10 * f, h_defect=0.03 * f, refine_radius=0.5)
        fl = load_fluid_mesh(build_mesh_file(p.mesh_geometry(), mesh_cache))
        host = fl.locator.locate(x, z)
        phi = {}
        for g in (4, 16):
            k = KernelSolidFraction(fl.vertices, fl.triangles, 4 * D, grid_per_halfwidth=g,
                                    pipe=(1.0, 1.0, 0.5), max_grid_cells=None)
            phi[g] = k.solid_area(x, z, r, host) / fl.cell_areas
        err = np.abs(phi[4] - phi[16])
        assert err.max() < tol and np.percentile(err, 99) < tol99, (f, err.max())


def test_kernel_coupling_runs_and_balances(mesh_cache, packing):
    x, z, r = packing
    c = SeepageCoupling(SeepageParams(porosity_method="kernel", kernel_diameters=4.0),
                        mesh_cache)
    fx, fz = c.update(x, z, r)
    assert np.all(np.isfinite(fx)) and np.all(np.isfinite(fz))
    assert abs(c.boundary_fluxes()["imbalance"]) < 1e-8
    assert np.all((c.porosity >= 0.10) & (c.porosity <= 0.90))
    t0 = time.perf_counter()
    c.update(x, z, r)
    assert time.perf_counter() - t0 < 2.0  # ~0.1-0.25 s measured on a loaded machine


def test_kernel_params_refused():
    from leakdem.seepage import SeepageParamError
    with pytest.raises(SeepageParamError):
        SeepageParams(porosity_method="kernel", kernel_diameters=0.0)
    with pytest.raises(SeepageParamError):
        SeepageParams(porosity_method="smooth")
