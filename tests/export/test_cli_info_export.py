"""`leakdem info` and `leakdem export` from the command line; --help of every subcommand."""
import json
import os
import subprocess
import sys

import h5py
import pytest

from leakdem.cli import EXIT_BAD_INPUT, EXIT_OK, build_parser, main


def _subcommands():
    ap = build_parser()
    action = next(a for a in ap._actions if a.dest == "command")
    return sorted(action.choices)


@pytest.mark.parametrize("cmd", _subcommands())
def test_help_of_every_subcommand_exits_0(cmd, capsys):
    with pytest.raises(SystemExit) as e:
        main([cmd, "--help"])
    assert e.value.code == 0
    assert capsys.readouterr().out.startswith("usage:")


def test_export_and_info_helps_state_units(capsys):
    for cmd in ("export", "info"):
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
    text = capsys.readouterr().out
    for unit in ("m/s", "Pa", "N/m", "(x, z, 0)", "SI units"):
        assert unit in " ".join(text.split()), unit


def test_info_on_a_case(artefacts, capsys):
    _, _, wet, _ = artefacts
    assert main(["info", str(wet)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "leakdem-case artefact, leakdem 0.1.0, seed 5" in out
    assert "config it came from:" in out and "case_name: wet" in out
    assert "git_revision:" in out and "removed_mass:" in out
    line = next(ln for ln in out.splitlines() if ln.split()[:1] == ["snapshots/00/szz"])
    assert line.split()[1:4] == ["10x17", "float64", "Pa"]
    assert main(["info", "--json", str(wet)]) == EXIT_OK
    d = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"non-JSON {c}"))
    with h5py.File(wet) as f:
        assert d["config"] == json.loads(f.attrs["config_json"])
        names = []
        f.visititems(lambda name, o: names.append(name) if isinstance(o, h5py.Dataset) else None)
    assert d["kind"] == "leakdem-case" and d["seed"] == 5
    assert [x["path"] for x in d["datasets"]] == names
    units = {x["path"]: x["units"] for x in d["datasets"]}
    assert units["snapshots/00/head"] == "m" and units["snapshots/00/particle_szz"] == "Pa"
    assert d["attributes"]["case"] == "wet"
    assert "t" in d["groups"]["snapshots/00"]


def test_info_on_a_bed(artefacts, capsys):
    _, bed, _, _ = artefacts
    assert main(["info", "--json", str(bed)]) == EXIT_OK
    d = json.loads(capsys.readouterr().out)
    assert d["kind"] == "leakdem-bed"
    assert d["config"]["geometry"]["width"] == 2.0
    r = next(x for x in d["datasets"] if x["path"] == "particles/r")
    assert r["units"] == "m" and r["dtype"] == "float64" and r["description"] == "radius"
    assert "porosity" in d["groups"]["report"]


def test_info_refuses_bad_paths_with_exit_2(tmp_path, caplog):
    assert main(["info", str(tmp_path / "missing.h5")]) == EXIT_BAD_INPUT
    assert "ARTEFACT" in caplog.text and "no such file" in caplog.text
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"\x00" * 64)
    assert main(["info", str(junk)]) == EXIT_BAD_INPUT
    assert "not HDF5" in caplog.text
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f.attrs["kind"] = "something-else"
    assert main(["info", str(foreign)]) == EXIT_BAD_INPUT
    assert "kind 'something-else'" in caplog.text
    assert main(["info", str(tmp_path)]) == EXIT_BAD_INPUT


def test_export_command(artefacts, tmp_path, capsys):
    _, _, wet, _ = artefacts
    out = tmp_path / "vtk"
    assert main(["export", str(wet), "--out", str(out), "--snapshot", "1"]) == EXIT_OK
    summary = json.loads(capsys.readouterr().out)
    assert len(summary["files"]) == 3 and all(os.path.isfile(p) for p in summary["files"])
    assert main(["export", str(wet), "--out", str(out), "--snapshot", "9"]) == EXIT_BAD_INPUT


def test_entry_point_exit_code_on_a_missing_file(tmp_path):
    r = subprocess.run([sys.executable, "-m", "leakdem.cli", "info", str(tmp_path / "nope.h5")],
                       capture_output=True, text=True, env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    assert r.returncode == EXIT_BAD_INPUT
    assert "ARTEFACT" in r.stderr and "nope.h5" in r.stderr
