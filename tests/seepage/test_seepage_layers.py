"""Layered soil: a prescribed K given as horizontal layers, parallel and series to the flow."""
import numpy as np
import pytest

from leakdem.seepage.darcy import DarcySolver, load_fluid_mesh
from leakdem.seepage.layers import (layer_area_fraction, layered_face_multiplier,
                                    layered_multiplier)
from leakdem.verify.darcy_layers import unit_square_mesh

Z_I = 0.5037      # interface, off the mesh faces
CONTRAST = 100.0  # K2 / K1


@pytest.fixture(scope="module")
def square50(tmp_path_factory):
    return load_fluid_mesh(unit_square_mesh(tmp_path_factory.mktemp("layers") / "sq50.msh", 1.0 / 50))


def flux(fl, inlet, outlet, layers=None, cell_k=None):
    s = DarcySolver(fl, {inlet: 1.0, outlet: 0.0}, tolerance=1e-12, layers=layers)
    s.solve(np.ones(fl.n_cells) if cell_k is None else cell_k)
    return s.boundary_flux(outlet), s


def test_area_fraction_exact(square50):
    fl = square50
    f = layer_area_fraction(fl.vertices, fl.triangles, Z_I, 1.0)
    assert np.all((f >= 0) & (f <= 1))
    assert np.sum(f * fl.cell_areas) == pytest.approx(1.0 - Z_I, rel=1e-12)
    cut = (f > 0) & (f < 1)
    assert cut.sum() > 50  # the interface really cuts cells
    m = layered_multiplier(fl.vertices, fl.triangles, [(Z_I, 1.0, CONTRAST)])
    assert np.sum(m * fl.cell_areas) == pytest.approx(Z_I + CONTRAST * (1 - Z_I), rel=1e-12)


def test_parallel_and_series_layers_within_one_percent(square50):
    # Two layers K and 100 K, interface off the faces, cells of 1/50 of the domain: the
    # flux along the layers must be the arithmetic value, across them the harmonic one.
    fl = square50
    layers = [(Z_I, 2.0, CONTRAST)]
    arith = Z_I + CONTRAST * (1 - Z_I)
    harm = 1.0 / (Z_I + (1 - Z_I) / CONTRAST)
    q_par, s = flux(fl, "left", "right", layers)
    q_ser, _ = flux(fl, "bottom", "top", layers)
    assert abs(q_par / arith - 1) < 0.01, q_par / arith - 1     # measured -0.5 %
    assert abs(q_ser / harm - 1) < 0.01, q_ser / harm - 1       # measured +0.6 %
    # The cell value is the area-weighted mean.
    assert np.allclose(s.cell_multiplier,
                       layered_multiplier(fl.vertices, fl.triangles, layers))
    # What the layers replace: a cell-centre K loses flux along the layers, and the
    # area-weighted cell value alone overshoots across them (the reason for face values).
    centre = np.where(fl.cell_centres[:, 1] > Z_I, CONTRAST, 1.0)
    mean = layered_multiplier(fl.vertices, fl.triangles, layers)
    q_ser_mean, _ = flux(fl, "bottom", "top", cell_k=mean)
    assert abs(q_ser_mean / harm - 1) > abs(q_ser / harm - 1)
    q_par_centre, _ = flux(fl, "left", "right", cell_k=centre)
    assert q_par_centre < q_par


def test_uniform_layers_change_nothing(square50):
    fl = square50
    m = layered_face_multiplier(fl, [(0.2, 0.4, 1.0)])
    assert np.allclose(m, 1.0, rtol=0, atol=1e-12)
    q0, _ = flux(fl, "left", "right")
    q1, _ = flux(fl, "left", "right", [(-1.0, 2.0, 3.0)])
    assert q1 == pytest.approx(3.0 * q0, rel=1e-10)


def test_bad_layers_refused():
    from leakdem.seepage.layers import check_layers
    for bad in ([(0.5, 0.4, 1.0)], [(0.0, 1.0, -1.0)], [(0.0, 0.6, 2.0), (0.5, 1.0, 2.0)],
                [(0.0, 1.0)]):
        with pytest.raises(ValueError):
            check_layers(bad)


def test_kozeny_carman_of_a_layered_packing_series_and_parallel(mesh_cache):
    """K from a packing of two grain sizes: fine disks (d1 = 1 cm) below z = 0.5, coarse
    (d2 = 2.5 cm) above, each on a square lattice (porosity 1 - pi/4), binned by the
    kernel method; each band's own d enters Kozeny-Carman through ``grain_layers``.
    Flow along the layers must carry the arithmetic mean of the two Kozeny-Carman
    values, across them the harmonic mean. Measured: -0.4 % and +0.4 %; 1.5 % allowed."""
    from leakdem.seepage.coupling import SeepageParams
    from leakdem.seepage.kernel import KernelSolidFraction
    from leakdem.seepage.mesh import BoxGeometry, build_mesh_file
    from leakdem.seepage.permeability import kozeny_carman
    from leakdem.seepage.porosity import cell_porosity

    z_i, r1, r2 = 0.5, 0.005, 0.0125
    fl = load_fluid_mesh(build_mesh_file(BoxGeometry(1.0, 1.0, 0.1), mesh_cache))

    def lattice(r, z0, z1):
        xs, zs = np.arange(r, 1.0, 2 * r), np.arange(z0 + r, z1, 2 * r)
        X, Z = np.meshgrid(xs, zs)
        return X.ravel(), Z.ravel(), np.full(X.size, r)

    x, z, r = (np.concatenate(v) for v in zip(lattice(r1, 0.0, z_i), lattice(r2, z_i, 1.0)))
    kernel = KernelSolidFraction(fl.vertices, fl.triangles, 0.1, pipe=None)
    n, _ = cell_porosity(fl.locator, fl.cell_areas, x, z, r, method="kernel", kernel=kernel)
    p = SeepageParams(d_p=2 * r1, grain_layers=((0.0, z_i, 2 * r1), (z_i, 1.0, 2 * r2)))
    assert p.conductivity_layers() == ((0.0, z_i, 1.0), (z_i, 1.0, (r2 / r1) ** 2))
    K = kozeny_carman(np.clip(n, 0.1, 0.9), p.d_p)
    n_lat = 1.0 - np.pi / 4.0
    K1, K2 = kozeny_carman(n_lat, 2 * r1), kozeny_carman(n_lat, 2 * r2)
    for inlet, outlet, want in (("left", "right", z_i * K1 + (1 - z_i) * K2),
                                ("bottom", "top", 1.0 / (z_i / K1 + (1 - z_i) / K2))):
        s = DarcySolver(fl, {inlet: 1.0, outlet: 0.0}, tolerance=1e-12, layers=p.conductivity_layers())
        s.solve(K)
        assert abs(s.boundary_flux(outlet) / want - 1) < 0.015, (inlet, s.boundary_flux(outlet) / want - 1)


def test_combine_layers_multiplies_overlapping_bands():
    from leakdem.seepage.layers import combine_layers
    out = combine_layers([(0.0, 2.0, 3.0)], [(1.0, 4.0, 0.5)])
    assert out == [(0.0, 1.0, 3.0), (1.0, 2.0, 1.5), (2.0, 4.0, 0.5)]
    assert combine_layers([], [(1.0, 2.0, 4.0)]) == [(1.0, 2.0, 4.0)]
