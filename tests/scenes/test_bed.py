"""Bed generation: porosity target, equilibrium, overburden stress, uniformity (claim C3)."""
import h5py
import numpy as np
import pytest

from leakdem.config import SceneConfig
from leakdem.errors import ConfigError
from leakdem.scenes.bed import (GenerationError, generate_bed, interior_porosity, load_bed_state,
                                write_bed)

# A reduced box (2 m x 1 m, pipe 0.25 m) at the paper's particle size: ~9k disks.
MINI = {
    "geometry": {"width": 2.0, "height": 1.0, "pipe_x": 1.0, "pipe_z": 0.3, "pipe_diameter": 0.25},
    "bed": {"stress_cell": 0.1, "seed": 3},
}


@pytest.fixture(scope="module")
def mini_bed(tmp_path_factory):
    cfg = SceneConfig.from_dict(MINI)
    sim, report = generate_bed(cfg)
    path = tmp_path_factory.mktemp("bed") / "bed.h5"
    write_bed(path, sim, cfg, report, raw_config=MINI)
    return cfg, sim, report, path


def test_porosity_and_equilibrium(mini_bed):
    cfg, sim, report, _ = mini_bed
    a = sim.p.alive
    n = interior_porosity(sim.p.x[a], sim.p.z[a], sim.p.r[a], cfg)
    assert n == pytest.approx(0.16, abs=0.005)
    assert report["unbalanced_force_ratio"] < 1e-4
    # Levelled: no centre above the surface height (beyond the last equilibration's creep).
    assert sim.p.z[a].max() <= cfg.geometry.height + 0.1 * cfg.particles.radius_range[0]


def test_vertical_stress_matches_overburden(mini_bed):
    cfg, _, _, path = mini_bed
    with h5py.File(path) as f:
        pr = f["profiles"]
        z, szz, ov = pr["stress_z"][()], pr["szz_mean"][()], pr["overburden"][()]
    top = cfg.geometry.height
    depth = top - z
    sel = (depth > 0.15) & (depth < 0.85)
    assert sel.sum() >= 5
    np.testing.assert_allclose(szz[sel], ov[sel], rtol=0.05)


def test_stress_uniform_across_x_away_from_pipe(mini_bed):
    """Claim C3: before leakage the vertical stress is uniform at a given elevation.

    Averaged over cells of about 17 mean diameters (0.25 m here): smaller cells resolve
    the force chains themselves (+-20 % at 13 diameters)."""
    from leakdem.measure import stress_grid
    cfg, _, _, path = mini_bed
    sim = load_bed_state(path)
    c = sim.contacts()
    cell = 0.25
    f = stress_grid(c.cx, c.cz, c.fx, c.fz, c.lx, c.lz, (0.0, 2.0, 0.0, 1.0), cell)
    row = int(np.argmin(np.abs(f.z - 0.6)))
    keep = (f.x > cell) & (f.x < 2.0 - cell) & (np.abs(f.x - cfg.geometry.pipe_x) > 0.3)
    vals = f.szz[row, keep]
    assert vals.size >= 4
    assert np.all(np.abs(vals / vals.mean() - 1) < 0.10)


def test_artefact_holds_state_and_provenance(mini_bed):
    cfg, sim, _, path = mini_bed
    with h5py.File(path) as f:
        assert f.attrs["kind"] == "leakdem-bed"
        assert f.attrs["seed"] == 3
        assert "config_json" in f.attrs and "git_revision" in f.attrs
        assert f["particles/x"].attrs["units"] == "m"
        assert f["particles/layer"][()].max() == cfg.bed.n_layers - 1
    restored = load_bed_state(path, expect_scale=1.0)
    assert restored.n_alive == sim.n_alive
    with pytest.raises(ConfigError, match="particle_scale"):
        load_bed_state(path, expect_scale=2.0)


def test_unreachable_porosity_fails_without_artefact(tmp_path):
    cfg = SceneConfig.from_dict({**MINI, "geometry": {**MINI["geometry"], "width": 1.0, "pipe_x": 0.5},
                                 "bed": {"porosity": 0.11, "seed": 1, "max_steps": 4000}})
    with pytest.raises(GenerationError, match="porosity"):
        generate_bed(cfg)


@pytest.mark.parametrize("section, key, value, match", [
    ("particles", "r_min", 0.01, "particles.r_min"),
    ("particles", "r_max", -1.0, "particles.r_max"),
    ("geometry", "pipe_x", 7.9, "geometry.pipe_x"),
    ("geometry", "pipe_z", 3.9, "geometry.pipe_z"),
    ("bed", "porosity", 1.2, "bed.porosity"),
    ("bed", "porosity", 0.0, "bed.porosity"),
    ("bed", "porosity", 0.05, "bed.porosity"),
    ("bed", "colour", 3, "bed.colour"),
    ("bed", "seed", "one", "bed.seed"),
])
def test_bad_bed_input_is_refused_before_work(section, key, value, match):
    with pytest.raises(ConfigError, match=match):
        SceneConfig.from_dict({section: {key: value}})
