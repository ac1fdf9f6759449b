"""Layered ground: each layer's disks in their band, with their own radii and density;
the interface after settling where the config puts it; the record in the bed artefact."""
import json

import h5py
import numpy as np
import pytest

from leakdem.config import SceneConfig
from leakdem.scenes.bed import generate_bed, layer_interfaces, write_bed

# A small box (1.2 m x 0.8 m, pipe 0.2 m) at particle_scale 2: fine sand (d 3 cm) up to
# 0.45 m under a coarse fill (d 6 cm, denser grains): about 720 disks.
TWO_LAYER = {
    "geometry": {"width": 1.2, "height": 0.8, "pipe_x": 0.6, "pipe_z": 0.25, "pipe_diameter": 0.2},
    "particles": {"particle_scale": 2.0,
                  "layers": [{"top": 0.45, "name": "sand"},
                             {"r_min": 0.012, "r_max": 0.018, "density": 2000.0, "name": "fill"}]},
    "bed": {"stress_cell": 0.1, "seed": 3, "interior_margin": 3},
}


@pytest.fixture(scope="module")
def layered_bed(tmp_path_factory):
    cfg = SceneConfig.from_dict(TWO_LAYER)
    sim, report = generate_bed(cfg)
    path = tmp_path_factory.mktemp("bed") / "bed.h5"
    write_bed(path, sim, cfg, report, raw_config=TWO_LAYER)
    return cfg, sim, report, path


def test_each_layer_keeps_its_grains_and_density(layered_bed):
    cfg, sim, report, _ = layered_bed
    p, a = sim.p, sim.p.alive
    corr = report["radius_correction"]  # one factor on every radius (porosity target)
    for k, (rmin, rmax, rho) in enumerate([(0.012, 0.018, 1800.0), (0.024, 0.036, 2000.0)]):
        s = a & (p.layer == k)
        assert s.sum() > 100
        assert p.r[s].min() >= rmin * corr * (1 - 1e-12) and p.r[s].max() <= rmax * corr * (1 + 1e-12)
        np.testing.assert_allclose(p.m[s] / (np.pi * p.r[s] ** 2), rho, rtol=1e-12)
    assert set(np.unique(p.layer[a])) == {0, 1}


def test_interface_after_settling_within_half_a_coarse_diameter(layered_bed):
    # The interface is where the fine layer's share of the solid area crosses one half;
    # after compaction, deposition and levelling it must lie within half a mean diameter
    # of the coarse layer (3 cm) of the configured 0.45 m. Measured: +9.3 mm.
    cfg, sim, report, _ = layered_bed
    assert report["layer_interfaces_config"] == [0.45]
    (z_i,) = report["layer_interfaces_measured"]
    assert abs(z_i - 0.45) < 0.5 * 0.06, z_i
    # no fine grain floats far into the fill, no coarse grain sinks far into the sand
    p, a = sim.p, sim.p.alive
    assert p.z[a & (p.layer == 0)].max() < 0.45 + 0.06
    assert p.z[a & (p.layer == 1)].min() > 0.45 - 0.06


def test_layer_interface_measure_on_a_sharp_interface():
    # The measure itself: two blocks of disks meeting at 0.40 m, read back to a slab.
    cfg = SceneConfig.from_dict(TWO_LAYER)
    x, z = np.meshgrid(np.arange(0.01, 1.2, 0.02), np.arange(0.01, 0.8, 0.02))
    x, z = x.ravel(), z.ravel()
    layer = (z > 0.40).astype(int)
    (z_i,) = layer_interfaces(x, z, np.full(x.size, 0.01), layer, cfg)
    assert abs(z_i - 0.40) <= 0.06


def test_bed_artefact_records_layers_and_their_contact_model(layered_bed):
    cfg, _, _, path = layered_bed
    with h5py.File(path) as f:
        layers = json.loads(f.attrs["layers_json"])
        assert [L["name"] for L in layers] == ["sand", "fill"]
        assert layers[0]["z_top"] == 0.45 and layers[1]["z_top"] == 0.8
        assert layers[1]["r_min"] == pytest.approx(0.024) and layers[1]["density"] == 2000.0
        # no layer carries its own contact: every layer uses the contact section (one material)
        for L in layers:
            assert L["contact"]["per_layer"] is False
            assert L["contact"]["friction"] == cfg.contact.friction
        assert "ground layer" in f["particles/layer"].attrs["description"]
