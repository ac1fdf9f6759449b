"""Leakage cases at their extremes, on the tiny scene: water exactly at the crown or just
above it, no water, an opening too narrow to erode, particles thrown out of the box, and
a bed emptied around the opening. Each run finishes (or is refused before any work), stays
finite and keeps its mass balance."""
import dataclasses
import logging

import h5py
import numpy as np
import pytest

from leakdem.cli import EXIT_BAD_INPUT, main
from leakdem.errors import ConfigError
from leakdem.scenes.bed import load_bed_state, write_bed
from leakdem.scenes.case import SERIES, CaseRun, run_case

MASS_TOL = 1e-12  # (remaining + removed - initial) / initial


def _series(path):
    with h5py.File(path) as f:
        return {k: f["series"][k][()] for k in SERIES}, {k: f["removed"][k][()] for k in f["removed"]}


# The water's regime is NaN where no water flows (a dry case, a water table at the crown).
FLOW_REGIME = ("re_mean", "re_opening", "orifice_ratio", "top_head")


def _assert_finite(path):
    with h5py.File(path) as f:
        wet = bool(np.any(f["series"]["inflow"][()] != 0))
        for k in SERIES:
            if k in FLOW_REGIME and not wet:
                assert np.all(np.isnan(f["series"][k][()])), k
                continue
            assert np.all(np.isfinite(f["series"][k][()])), k
        for s in f["snapshots"].values():
            for k in ("x", "z", "vx", "vz", "head", "gradient", "porosity_cells"):
                if k in s:
                    assert np.all(np.isfinite(s[k][()])), (s.name, k)


@pytest.fixture(scope="module")
def dry(tiny):
    """The dry case, run with the seepage classes made to fail if anything touches them."""
    import leakdem.seepage as seepage
    from leakdem.seepage.darcy import DarcySolver

    def forbidden(*a, **k):
        raise AssertionError("a case without water built a mesh or solved a flow")

    out = tiny.root / "dry.h5"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(seepage, "SeepageCoupling", forbidden)
        mp.setattr(DarcySolver, "solve", forbidden)
        summary = run_case(tiny.run(), "dry", tiny.bed, out, progress=False)
    return summary, out


def test_no_water_builds_no_mesh_and_solves_nothing(dry):
    summary, out = dry
    assert not out.with_suffix(".work").joinpath("mesh").exists()
    assert abs(summary["mass_balance_error"]) < MASS_TOL
    ser, _ = _series(out)
    assert np.all(ser["inflow"] == 0.0) and np.all(ser["outflow"] == 0.0)
    with h5py.File(out) as f:
        assert not any("head" in s for s in f["snapshots"].values())
    _assert_finite(out)


def test_water_table_exactly_at_the_crown_is_the_dry_case(tiny, dry):
    """At gwl = crown there is no saturated sand above the pipe: no mesh, no flow, and
    the run is the dry run step for step."""
    run = tiny.run(cases={"crown": {"defect_width": tiny.width, "gwl": 0.35}})
    assert run.cases["crown"].gwl == run.scene.geometry.crown  # exactly, as written
    out = tiny.root / "crown.h5"
    summary = run_case(run, "crown", tiny.bed, out, progress=False)
    assert not out.with_suffix(".work").joinpath("mesh").exists()
    assert abs(summary["mass_balance_error"]) < MASS_TOL
    _assert_finite(out)
    ser, rem = _series(out)
    ser_dry, rem_dry = _series(dry[1])
    assert np.all(ser["outflow"] == 0.0)
    for k in SERIES:
        np.testing.assert_array_equal(ser[k], ser_dry[k], err_msg=k)
    np.testing.assert_array_equal(rem["id"], rem_dry["id"])


def test_water_table_a_hair_above_the_crown_is_refused_before_work(tiny):
    """A saturated layer thinner than the finest fluid cell cannot be meshed: bad input,
    refused with exit code 2 before a work dir or artefact exists."""
    cases = {"hair": {"defect_width": tiny.width, "gwl": 0.355}}
    out = tiny.root / "hair.h5"
    with pytest.raises(ConfigError, match=r"cases\.hair.*thinner than h_defect"):
        CaseRun(tiny.run(cases=cases), "hair", tiny.bed, out, progress=False)
    cfg = tiny.config_file("hair.yaml", cases=cases)
    assert main(["-q", "case", "--config", str(cfg), "--bed", str(tiny.bed), "--case", "hair",
                 "--out", str(out)]) == EXIT_BAD_INPUT
    assert not out.exists() and not out.with_suffix(".work").exists()


def test_opening_narrower_than_two_diameters_clogs(tiny, caplog):
    """W = 1.2 mean diameters (the largest disk just fits): warned as below the jam ratio,
    the run finishes its steps and reports the flow as arrested."""
    d = tiny.run().scene.particles.mean_diameter
    run = tiny.run(cases={"narrow": {"defect_width": 1.2 * d, "gwl": 0.0}})
    out = tiny.root / "narrow.h5"
    with caplog.at_level(logging.WARNING, logger="leakdem.scenes.case"):
        summary = run_case(run, "narrow", tiny.bed, out, progress=False)
    assert any("jam" in r.getMessage() and "narrow" in r.getMessage() for r in caplog.records)
    assert summary["duration"] >= run.duration() - summary["dt"]
    assert summary["flow_arrested"]
    with h5py.File(out) as f:
        assert bool(f.attrs["flow_arrested"])
        assert f.attrs["removed_count"] <= 5  # a few grains pass before the arch forms
    assert abs(summary["mass_balance_error"]) < MASS_TOL
    _assert_finite(out)


def test_opening_narrower_than_the_smallest_particle_is_refused(tiny):
    # Refused when the profile loads (RunConfig.from_dict), before any job or bed.
    d_min = 2.0 * tiny.run().scene.particles.radius_range[0]
    with pytest.raises(ConfigError, match="smallest particle diameter") as exc:
        tiny.run(cases={"shut": {"defect_width": 0.9 * d_min, "gwl": 0.0}})
    assert exc.value.key == "cases.shut.defect_width"
    # A stricter floor may still be asked for.
    with pytest.raises(ConfigError, match="min_opening_diameters"):
        tiny.run(cases={"n": {"defect_width": 0.1, "gwl": 0.0}}, min_opening_diameters=4.0)


def test_particles_thrown_out_of_the_box_are_logged_as_escaped(tiny, monkeypatch):
    """Five surface grains launched upward at 10 m/s leave the domain (top at 2.1 x the
    box height): logged as kind 2, not counted as eroded, mass balance to 1e-12."""
    launched = []
    setup = CaseRun._setup

    def launch(self):
        sim, coupling = setup(self)
        p = sim.p
        top = np.argsort(np.where(p.alive, p.z, -np.inf))[-5:]
        p.vz[top] = 10.0
        p.vx[top] = 0.0
        launched.extend(p.ids[top].tolist())
        return sim, coupling

    monkeypatch.setattr(CaseRun, "_setup", launch)
    out = tiny.root / "escape.h5"
    summary = run_case(tiny.run(), "dry", tiny.bed, out, progress=False)
    assert summary["escaped_count"] == 5
    assert abs(summary["mass_balance_error"]) < MASS_TOL
    _, rem = _series(out)
    assert sorted(rem["id"][rem["kind"] == 2].tolist()) == sorted(launched)
    assert summary["removed_mass"] == pytest.approx(rem["mass"][rem["kind"] == 1].sum(), rel=1e-12)
    _assert_finite(out)


def test_bed_emptied_around_the_opening(tiny):
    """No particle within 3 mean diameters of the opening's centre: the fluid cells there
    are empty (porosity clipped to n_max), the sand above falls into the void, the run
    finishes with finite fields, heads within the fixed heads and mass balance. Centre
    binning, whose cells see only the disks whose centres they hold (the kernel porosity
    spreads the neighbours' area 4 diameters into the void)."""
    run = tiny.run()
    run = dataclasses.replace(run, seepage=dataclasses.replace(run.seepage, porosity_method="centre"))
    g = run.scene.geometry
    d = run.scene.particles.mean_diameter
    sim = load_bed_state(tiny.bed)
    p = sim.p
    void = np.hypot(p.x - g.pipe_x, p.z - g.crown) < 3.0 * d
    assert sim.delete(void) > 10
    bed = tiny.root / "bed_void.h5"
    write_bed(bed, sim, run.scene, tiny.report, raw_config=tiny.raw)
    out = tiny.root / "void.h5"
    summary = run_case(run, "wet", bed, out, progress=False)
    assert abs(summary["mass_balance_error"]) < MASS_TOL
    _assert_finite(out)
    with h5py.File(out) as f:
        s0 = f["snapshots/00"]
        assert s0["porosity_cells"][()].max() == run.seepage.n_max
        tri = s0["triangles"][()]
        centres = s0["vertices"][()][tri].mean(axis=1)
        near = np.hypot(centres[:, 0] - g.pipe_x, centres[:, 1] - g.crown) < 2.0 * d
        assert near.any() and np.all(s0["porosity_cells"][()][near] == run.seepage.n_max)
        z_def = g.pipe_z + g.pipe_radius * np.sqrt(1.0 - (tiny.width / g.pipe_diameter) ** 2)
        for s in f["snapshots"].values():
            h = s["head"][()]
            assert h.min() >= z_def - 1e-9 and h.max() <= 0.6 + 1e-9
        assert np.all(f["series/outflow"][()] > 0.0)
