"""VTK export of case and bed artefacts, read back with VTK's own XML readers (and meshio)."""
import logging
import shutil
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLUnstructuredGridReader

from leakdem.config import RunConfig
from leakdem.dem import Simulation
from leakdem.errors import ConfigError
from leakdem.export import export_artefact
from leakdem.seepage import kozeny_carman


def _read(path):
    r = vtkXMLPolyDataReader() if str(path).endswith(".vtp") else vtkXMLUnstructuredGridReader()
    r.SetFileName(str(path))
    r.Update()
    return r.GetOutput()


def _pt(data, name):
    return vtk_to_numpy(data.GetPointData().GetArray(name))


def _cell(data, name):
    return vtk_to_numpy(data.GetCellData().GetArray(name))


def _pvd(path):
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


@pytest.fixture(scope="module")
def wet_export(artefacts, tmp_path_factory):
    _, _, wet, _ = artefacts
    out = tmp_path_factory.mktemp("vtk_wet")
    return export_artefact(wet, out), out


def test_particles_match_the_snapshot(artefacts, wet_export):
    _, _, wet, _ = artefacts
    summary, out = wet_export
    assert summary["particle_stress"] == "particles"
    with h5py.File(wet) as f:
        keys = sorted(f["snapshots"])
        assert summary["snapshots"] == keys
        for k in keys:
            g = f["snapshots"][k]
            pd = _read(out / f"{wet.stem}_particles_{k}.vtp")
            n = g["x"].shape[0]
            assert pd.GetNumberOfPoints() == n
            assert pd.GetNumberOfVerts() == n
            pts = vtk_to_numpy(pd.GetPoints().GetData())
            # (x, z, 0): the model's height is VTK's y, so the XY view is upright.
            np.testing.assert_array_equal(pts, np.column_stack([g["x"][()], g["z"][()], np.zeros(n)]))
            np.testing.assert_array_equal(_pt(pd, "radius"), g["r"][()])
            np.testing.assert_array_equal(_pt(pd, "displacement")[:, :2], np.column_stack([g["ux"][()], g["uz"][()]]))
            np.testing.assert_array_equal(_pt(pd, "velocity")[:, :2], np.column_stack([g["vx"][()], g["vz"][()]]))
            np.testing.assert_array_equal(_pt(pd, "displacement")[:, 2], 0.0)
            np.testing.assert_array_equal(_pt(pd, "layer"), g["layer"][()])
            s = _pt(pd, "stress")
            assert s.shape == (n, 9)
            np.testing.assert_array_equal(s[:, 0], g["particle_sxx"][()])
            np.testing.assert_array_equal(s[:, 4], g["particle_szz"][()])
            np.testing.assert_array_equal(s[:, 1], g["particle_sxz"][()])
            np.testing.assert_array_equal(s[:, 3], s[:, 1])
            np.testing.assert_array_equal(_pt(pd, "szz"), g["particle_szz"][()])
            t = vtk_to_numpy(pd.GetFieldData().GetArray("TimeValue"))
            assert t[0] == g.attrs["t"]


def test_contact_network_matches_the_snapshot(artefacts, wet_export):
    _, _, wet, _ = artefacts
    _, out = wet_export
    with h5py.File(wet) as f:
        for k in sorted(f["snapshots"]):
            g = f["snapshots"][k]
            pd = _read(out / f"{wet.stem}_contacts_{k}.vtp")
            nc = g["fn"].shape[0]
            assert nc > 0
            assert pd.GetNumberOfLines() == nc
            np.testing.assert_array_equal(_cell(pd, "fn"), g["fn"][()])
            pts = vtk_to_numpy(pd.GetPoints().GetData())
            np.testing.assert_array_equal(pts[0::2, :2], np.column_stack([g["ci_x"][()], g["ci_z"][()]]))
            np.testing.assert_array_equal(pts[1::2, :2], np.column_stack([g["cj_x"][()], g["cj_z"][()]]))
            conn = vtk_to_numpy(pd.GetLines().GetConnectivityArray())
            np.testing.assert_array_equal(conn, np.arange(2 * nc))


def test_fluid_mesh_matches_the_snapshot(artefacts, wet_export):
    cfg, _, wet, _ = artefacts
    _, out = wet_export
    run = RunConfig.from_dict(cfg)
    sp = run.seepage
    d_p = run.scene.particles.mean_diameter
    with h5py.File(wet) as f:
        for k in sorted(f["snapshots"]):
            g = f["snapshots"][k]
            path = out / f"{wet.stem}_fluid_{k}.vtu"
            ug = _read(path)
            nt = g["triangles"].shape[0]
            assert ug.GetNumberOfCells() == nt
            assert ug.GetNumberOfPoints() == g["vertices"].shape[0]
            assert set(np.unique([ug.GetCellType(q) for q in range(nt)])) == {5}  # VTK_TRIANGLE
            np.testing.assert_array_equal(_cell(ug, "head"), g["head"][()])
            np.testing.assert_array_equal(_cell(ug, "hydraulic_gradient")[:, :2], g["gradient"][()])
            np.testing.assert_array_equal(_cell(ug, "porosity"), g["porosity_cells"][()])
            n = np.clip(g["porosity_cells"][()], sp.n_min, sp.n_max)
            K = kozeny_carman(n, d_p, C0=sp.C0, rho_w=sp.rho_w, g=9.81, mu=sp.mu)
            np.testing.assert_allclose(_cell(ug, "permeability"), K, rtol=1e-14)
            # an independent reader sees the same mesh and head
            m = meshio.read(path)
            np.testing.assert_array_equal(m.cells_dict["triangle"], g["triangles"][()])
            np.testing.assert_array_equal(m.points[:, :2], g["vertices"][()])
            np.testing.assert_array_equal(m.cell_data["head"][0], g["head"][()])


def test_time_series_lists_every_snapshot_with_its_time(artefacts, wet_export):
    _, _, wet, _ = artefacts
    summary, out = wet_export
    with h5py.File(wet) as f:
        keys = sorted(f["snapshots"])
        times = [float(f["snapshots"][k].attrs["t"]) for k in keys]
    assert len(summary["time_series"]) == 3
    for kind, ext in (("particles", "vtp"), ("contacts", "vtp"), ("fluid", "vtu")):
        entries = _pvd(out / f"{wet.stem}_{kind}.pvd")
        assert [t for t, _ in entries] == times
        assert [name for _, name in entries] == [f"{wet.stem}_{kind}_{k}.{ext}" for k in keys]
        assert all((out / name).is_file() for _, name in entries)  # relative to the .pvd


def test_one_snapshot_and_no_water(artefacts, tmp_path):
    _, _, wet, dry = artefacts
    s = export_artefact(wet, tmp_path / "one", snapshot=-1)
    with h5py.File(wet) as f:
        last = sorted(f["snapshots"])[-1]
        t_end = float(f["snapshots"][last].attrs["t"])
    assert s["snapshots"] == [last]
    assert _pvd(tmp_path / "one" / f"{wet.stem}_particles.pvd") == [(t_end, f"{wet.stem}_particles_{last}.vtp")]
    s = export_artefact(dry, tmp_path / "dry")
    assert not list((tmp_path / "dry").glob("*fluid*"))  # no water: no mesh
    assert len(s["time_series"]) == 2


def test_older_artefact_falls_back_to_the_cell_stress(artefacts, tmp_path, caplog):
    _, _, wet, _ = artefacts
    old = tmp_path / "old.h5"
    shutil.copy(wet, old)
    with h5py.File(old, "a") as f:
        for k in f["snapshots"]:
            for name in ("particle_sxx", "particle_szz", "particle_sxz"):
                del f["snapshots"][k][name]
    with caplog.at_level(logging.WARNING, logger="leakdem"):
        s = export_artefact(old, tmp_path / "vtk", snapshot=2)
    assert s["particle_stress"] == "cells"
    assert "szz_cells" in caplog.text
    with h5py.File(old) as f:
        g = f["snapshots"][s["snapshots"][0]]
        x, z, sx, sz, szz = (g[k][()] for k in ("x", "z", "sx", "sz", "szz"))
    pd = _read(tmp_path / "vtk" / f"old_particles_{s['snapshots'][0]}.vtp")
    assert pd.GetPointData().GetArray("stress") is None
    got = _pt(pd, "szz_cells")
    # each particle carries the value of the cell its centre lies in
    ix = np.clip(np.searchsorted(sx - 0.5 * (sx[1] - sx[0]), x, side="right") - 1, 0, sx.size - 1)
    iz = np.clip(np.searchsorted(sz - 0.5 * (sz[1] - sz[0]), z, side="right") - 1, 0, sz.size - 1)
    np.testing.assert_array_equal(got, szz[iz, ix])


def test_bed_final_state(artefacts, tmp_path):
    _, bed, _, _ = artefacts
    s = export_artefact(bed, tmp_path)
    assert s["time_series"] == []
    with h5py.File(bed) as f:
        n = f["particles/x"].shape[0]
        x, ids = f["particles/x"][()], f["particles/id"][()]
        sim = Simulation.read_state(f["state"])
    pd = _read(tmp_path / "bed_particles.vtp")
    assert pd.GetNumberOfPoints() == n
    np.testing.assert_array_equal(vtk_to_numpy(pd.GetPoints().GetData())[:, 0], x)
    np.testing.assert_array_equal(_pt(pd, "id"), ids)
    np.testing.assert_array_equal(_pt(pd, "displacement"), 0.0)  # the bed is the reference state
    assert np.median(_pt(pd, "szz")) > 0
    cd = _read(tmp_path / "bed_contacts.vtp")
    c = sim.contacts()
    assert cd.GetNumberOfLines() == c.i.size
    np.testing.assert_array_equal(_cell(cd, "fn"), c.fn)


def test_bad_inputs_write_nothing(artefacts, tmp_path):
    _, bed, wet, _ = artefacts
    out = tmp_path / "out"
    with pytest.raises(ConfigError, match="--snapshot"):
        export_artefact(wet, out, snapshot=99)
    with pytest.raises(ConfigError, match="--snapshot"):
        export_artefact(bed, out, snapshot=0)
    with pytest.raises(ConfigError, match="ARTEFACT.*no such file"):
        export_artefact(tmp_path / "missing.h5", out)
    junk = tmp_path / "junk.h5"
    junk.write_text("not hdf5")
    with pytest.raises(ConfigError, match="not HDF5"):
        export_artefact(junk, out)
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = [1.0]
    with pytest.raises(ConfigError, match="no 'kind' attribute"):
        export_artefact(foreign, out)
    assert not out.exists()
    afile = tmp_path / "afile"
    afile.write_text("")
    with pytest.raises(ConfigError, match="--out"):
        export_artefact(wet, afile)


def test_partly_older_artefact_is_reported_as_mixed(artefacts, tmp_path):
    # A run resumed from a checkpoint of older code holds the stress in later snapshots only.
    _, _, wet, _ = artefacts
    old = tmp_path / "mixed.h5"
    shutil.copy(wet, old)
    with h5py.File(old, "a") as f:
        for name in ("particle_sxx", "particle_szz", "particle_sxz"):
            del f["snapshots/00"][name]
    s = export_artefact(old, tmp_path / "vtk")
    assert s["particle_stress"] == "mixed"
    assert _read(tmp_path / "vtk" / "mixed_particles_00.vtp").GetPointData().GetArray("szz_cells")
    assert _read(tmp_path / "vtk" / "mixed_particles_01.vtp").GetPointData().GetArray("stress")


def _datasets_without_units(path):
    missing = []

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and "units" not in obj.attrs:
            missing.append(name)
    with h5py.File(path) as f:
        f.visititems(visit)
    return missing


def test_every_dataset_of_every_artefact_has_units(artefacts):
    """The README's "every dataset has a units attribute", engine state included."""
    _, bed, wet, dry = artefacts
    with h5py.File(bed) as f:
        assert f["state/particles/vx"].attrs["units"] == "m/s"
        assert f["state/removed/time"].attrs["units"] == "s"
        assert f["state/engine/wvel"].attrs["units"] == "m/s"
    for path in (bed, wet, dry):
        assert _datasets_without_units(path) == [], path.name


def test_every_vtk_file_holds_time_value(artefacts, wet_export, tmp_path):
    """The README's "every VTK file holds TimeValue": case snapshots and the bed (0 s)."""
    _, bed, _, _ = artefacts
    summary, out = wet_export
    files = [f for f in summary["files"]]
    files += export_artefact(bed, tmp_path)["files"]
    assert any(f.endswith("bed_particles.vtp") for f in files)
    for f in files:
        t = _read(f).GetFieldData().GetArray("TimeValue")
        assert t is not None and t.GetNumberOfTuples() == 1, f
    for f in (tmp_path / "bed_particles.vtp", tmp_path / "bed_contacts.vtp"):
        assert vtk_to_numpy(_read(f).GetFieldData().GetArray("TimeValue"))[0] == 0.0
