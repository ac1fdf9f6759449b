"""End to end: the smoke profile runs every rule for real (minutes on two cores)."""
from __future__ import annotations

import csv
import shutil
import subprocess
import sys

import pytest

from conftest import REPO, copy_workflow, run_snakemake
from leakdem.report.figures import FIGURES


def workflow_subcommands() -> set:
    """The ``leakdem`` subcommands the workflow's rules call (read from their shell commands)."""
    import re
    text = "\n".join(p.read_text() for p in sorted((REPO / "workflow/rules").glob("*.smk")))
    return set(re.findall(r"\bleakdem ([a-z][a-z_-]*)", text))


def cli_subcommands() -> set:
    from leakdem.cli import build_parser
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return set(sub.choices)


def test_the_cli_has_every_subcommand_the_workflow_calls():
    """Fast, and never skipped: a subcommand the rules call but the CLI lacks fails here
    (the end-to-end run below would fail too, minutes later)."""
    called = workflow_subcommands()
    assert {"case", "bed", "shear", "calibrate", "figures", "claims", "report", "sweep"} <= called
    assert called <= cli_subcommands(), sorted(called - cli_subcommands())


@pytest.mark.slow
def test_smoke_profile_end_to_end(tmp_path):
    wf = copy_workflow(tmp_path / "wf")
    proc = run_snakemake(wf, "-j2", "--configfile", "config/smoke.yaml", timeout=3600, check=False)
    if proc.returncode != 0:
        logs = "\n".join(f"--- {p}\n{p.read_text()[-2000:]}" for p in (wf / "results/smoke/logs").rglob("*.log"))
        raise AssertionError(f"smoke workflow failed:\n{proc.stderr[-4000:]}\n{logs}")
    R = wf / "results/smoke"
    import yaml
    from leakdem.config import RunConfig
    from leakdem.naming import case_key
    run = RunConfig.from_dict(yaml.safe_load(open(wf / "config/smoke.yaml")))
    keys = sorted({case_key(c, 0) for c in run.cases.values()})
    assert len(keys) == 3
    for p in ["bed.h5", "shear.h5", "shear/sigma_50000.h5", "shear/sigma_100000.h5", "calibration.h5",
              "claims.csv", "claims.md", "report.md", "config.yaml"] + [f"cases/{k}.h5" for k in keys]:
        assert (R / p).exists(), p
    for name in FIGURES:
        assert (R / "figures" / f"{name}.png").exists(), name
    rows = list(csv.DictReader(open(R / "claims.csv")))
    # C1-C14 and the calibrated horizon's anchor line H, at each horizon the smoke run fixes
    ids = ["C1", "C2", "C3", "C4", "C5", "C5z"] + [f"C{i}" for i in range(6, 15)] + ["H"]
    assert len(rows) in (len(ids), 2 * len(ids)) and [r["id"] for r in rows[:len(ids)]] == ids
    assert (R / "peak_location.md").exists()
    # The calibration fed the chain: the bed and the cases ran on its micro-parameters.
    import h5py
    import json
    from leakdem.artefacts.calibration import read_calibration
    cal = read_calibration(R / "calibration.h5")
    assert 1 <= cal["n_trials"] <= 2
    for p in ["bed.h5"] + [f"cases/{k}.h5" for k in keys]:
        with h5py.File(R / p) as f:
            rec = json.loads(f.attrs["contact_json"])
            contact = json.loads(f.attrs["config_json"]).get("contact") or \
                json.loads(f.attrs["config_json"])["scene"]["contact"]
        assert rec["source"] == "calibrated" and rec["friction"] == cal["chosen"]["friction"], p
        assert contact["friction"] == cal["chosen"]["friction"], p
    c1 = rows[0]
    assert c1["id"] == "C1" and "calibrated phi" in c1["ours"] and "Table 2's own angle" in c1["ours"]
    for rule in ("calibrate", "bed", "shear_fit", "figures", "claims", "report"):
        assert (R / "benchmarks" / f"{rule}.tsv").exists(), rule
    # The frozen-packing inflow study runs on the smoke profile's baseline: every solve
    # conserves mass (the seepage's own balance) on both meshes it asks for.
    base = R / "cases" / f"{case_key(run.cases[sorted(run.cases)[0]], 0)}.h5"
    out = tmp_path / "inflow_mesh.md"
    proc = subprocess.run([sys.executable, "-m", "leakdem.studies.inflow_mesh", "--config", str(R / "config.yaml"),
                           "--case", str(base), "--case-name", sorted(run.cases)[0], "--factors", "1", "0.5",
                           "--times", "0", "end", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    imbalances = [float(row.split("|")[7]) for row in out.read_text().splitlines()
                  if row.startswith("| ") and "m^2/s" in row and row.split("|")[7].strip()]
    assert len(imbalances) == 4 and max(abs(v) for v in imbalances) < 1e-6, out.read_text()
    # A second run has nothing to do.
    again = run_snakemake(wf, "-n", "--configfile", "config/smoke.yaml").stdout
    assert "Nothing to be done" in again or "Job stats" not in again
    shutil.rmtree(wf / ".snakemake", ignore_errors=True)
