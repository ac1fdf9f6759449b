"""A layer with its own contact, source calibrated, gets its own calibration job, whose
artefact the bed and every case take (dry run of the two_layer example profile)."""
from __future__ import annotations

import shutil
from pathlib import Path

from conftest import job_counts, run_snakemake

EXAMPLE = Path(__file__).resolve().parents[2] / "config" / "examples" / "two_layer.yaml"


def test_two_layer_example_plans_a_calibration_for_its_fill(workflow_copy):
    cwd = workflow_copy
    shutil.copy(EXAMPLE, cwd / "two_layer.yaml")
    proc = run_snakemake(cwd, "-n", "-p", "--configfile", "two_layer.yaml", "--config", "overwrite=true")
    counts = job_counts(proc.stdout)
    assert counts["calibrate_layer"] == 1 and counts["calibrate"] == 1
    out = proc.stdout
    assert "leakdem calibrate --config results/two_layer/config.yaml --layer 1 " in out
    beds = [line for line in out.splitlines() if " leakdem bed " in line or " leakdem case " in line]
    assert beds and all("--layer-calibration results/two_layer/calibration_layer1.h5" in b for b in beds)
