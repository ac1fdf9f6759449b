"""The cluster profiles give a job's leakdem a grace period between SIGTERM and the kill
that fits a case's stop: a checkpoint written at the next safe step (measured at
particle_scale 3: 1.0 s from SIGTERM to exit; estimated ~20 s at the paper's scale)."""
from __future__ import annotations

import re
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
# The longest stop the profiles must allow for (the paper's scale, with a seepage solve).
STOP_SECONDS_SCALE_1 = 20


def test_slurm_signals_every_job_before_its_time_limit():
    prof = yaml.safe_load((REPO / "profiles/slurm/config.yaml").read_text())
    extra = prof["default-resources"]["slurm_extra"]
    m = re.fullmatch(r"'--signal=TERM@(\d+)'", extra)
    assert m, extra
    assert int(m.group(1)) >= 3 * STOP_SECONDS_SCALE_1
    assert prof["retries"] >= 1  # the retry is what resumes from the checkpoint
    # A rule's own slurm_extra replaces the default: the example keeps the flag.
    assert "--signal=TERM@" + m.group(1) in (REPO / "profiles/slurm/config.yaml").read_text().split(
        "set-resources:")[1]


def test_the_generic_profile_explains_its_grace_period():
    text = (REPO / "profiles/cluster-generic/config.yaml").read_text()
    prof = yaml.safe_load(text)
    assert prof["retries"] >= 1
    assert "kill_delay" in text and "-wa TERM -wt 2" in text
