"""A case job that finds its own valid checkpoint resumes from it (--auto-resume: what the
workflow's case jobs pass, so a cluster retry or a restarted run goes on from its last
checkpoint), giving the artefact an uninterrupted run gives; another case's checkpoint
is not resumed."""
from __future__ import annotations

import h5py
import numpy as np
import pytest

from leakdem.cli import EXIT_OK, EXIT_RUN_FAILED, main
from leakdem.errors import InstabilityError
from leakdem.scenes.case import SERIES, CaseRun


def _fail_after_checkpoints(monkeypatch, n):
    """The job dies (as if killed) right after its n-th checkpoint."""
    save = CaseRun._save_checkpoint
    count = []

    def save_then_die(self, sim, *args):
        save(self, sim, *args)
        count.append(sim.step)
        if len(count) == n:
            raise InstabilityError(f"stand-in for a job killed at step {sim.step}", step=sim.step)

    monkeypatch.setattr(CaseRun, "_save_checkpoint", save_then_die)
    return count


def _killed_after_one_checkpoint(tiny, tmp_path, monkeypatch):
    """A tiny case run into tmp_path/w that dies after its first checkpoint: (run, work, checkpoint)."""
    run = tiny.run()
    work = tmp_path / "w"
    _fail_after_checkpoints(monkeypatch, 1)
    with pytest.raises(InstabilityError):
        CaseRun(run, "dry", tiny.bed, tmp_path / "x.h5", work_dir=work, progress=False).execute()
    monkeypatch.undo()
    (ck,) = work.glob("checkpoint_*.h5")
    return run, work, ck


def _same(a_path, b_path):
    with h5py.File(a_path) as a, h5py.File(b_path) as b:
        for k in SERIES:
            np.testing.assert_array_equal(a["series"][k][()], b["series"][k][()], err_msg=k)
        np.testing.assert_array_equal(a["removed/id"][()], b["removed/id"][()])
        assert sorted(a["snapshots"]) == sorted(b["snapshots"])
        for s in a["snapshots"]:
            np.testing.assert_array_equal(a[f"snapshots/{s}/x"][()], b[f"snapshots/{s}/x"][()])


def test_a_retried_job_resumes_from_its_own_checkpoint(tiny, monkeypatch, caplog):
    cfg = tiny.config_file("auto.yaml")
    ref = tiny.root / "auto_ref.h5"
    argv = ["-q", "case", "--config", str(cfg), "--bed", str(tiny.bed), "--case", "dry", "--auto-resume"]
    assert main(argv + ["--out", str(ref)]) == EXIT_OK
    out = tiny.root / "auto.h5"
    steps = _fail_after_checkpoints(monkeypatch, 3)
    assert main(argv + ["--out", str(out)]) == EXIT_RUN_FAILED  # the first attempt dies
    work = out.with_suffix(".work")
    assert [c.name for c in sorted(work.glob("checkpoint_*.h5"))] == \
        [f"checkpoint_{s:012d}.h5" for s in steps[-2:]]
    monkeypatch.undo()
    caplog.clear()
    with caplog.at_level("INFO"):
        assert main(argv + ["--out", str(out)]) == EXIT_OK  # the retry, the same command
    assert f"resumed from checkpoint_{steps[-1]:012d}.h5" in caplog.text
    _same(ref, out)
    assert not list(work.glob("checkpoint_*.h5"))


def test_another_cases_checkpoint_is_not_resumed(tiny, tmp_path, monkeypatch, caplog):
    run, work, ck = _killed_after_one_checkpoint(tiny, tmp_path, monkeypatch)
    with h5py.File(ck, "r+") as f:
        f.attrs["fingerprint"] = "0123456789abcdef-r0"  # as if written with other settings
    cr = CaseRun(run, "dry", tiny.bed, tmp_path / "x.h5", work_dir=work, progress=False)
    assert cr.own_checkpoint() is None
    with caplog.at_level("INFO"):
        summary = cr.execute(resume="auto")
    assert "of other settings, not resumed" in caplog.text and "resumed from" not in caplog.text
    ref = tmp_path / "ref.h5"
    CaseRun(run, "dry", tiny.bed, ref, work_dir=tmp_path / "w2", progress=False).execute()
    _same(ref, tmp_path / "x.h5")
    assert summary["steps"] > 0


def test_a_commit_that_leaves_the_run_code_resumes_and_an_edit_of_it_does_not(tiny, tmp_path, monkeypatch,
                                                                              caplog):
    """A long run resumes across commits that touch the docs, reports or CLI (same run
    digest, other git revision), and not across an edit of the code that computes it."""
    run, work, ck = _killed_after_one_checkpoint(tiny, tmp_path, monkeypatch)
    with h5py.File(ck, "r+") as f:
        digest = f.attrs["run_digest"]
        f.attrs["git_revision"] = "f" * 40  # committed since, outside the run code
    cr = CaseRun(run, "dry", tiny.bed, tmp_path / "x.h5", work_dir=work, progress=False)
    assert cr.own_checkpoint() == ck
    with h5py.File(ck, "r+") as f:
        f.attrs["run_digest"] = "0" * 16 if digest != "0" * 16 else "1" * 16  # the physics edited since
    with caplog.at_level("INFO"):
        assert cr.own_checkpoint() is None
    assert "of other run code" in caplog.text


def test_the_run_digest_covers_the_physics_and_not_the_reports(tmp_path):
    import shutil

    from leakdem import io
    root = tmp_path / "leakdem"
    shutil.copytree(io.run_sources()[0].parent, root, ignore=shutil.ignore_patterns("__pycache__"))
    names = {p.relative_to(root).as_posix() for p in io.run_sources(root)}
    assert {"dem/kernels.py", "seepage/coupling.py", "scenes/case.py", "config/run.py"} <= names
    assert not any(n.startswith(("report/", "cli/")) for n in names)
    d0 = io.run_digest(root)
    (root / "report" / "ladder.py").write_text("# edited\n")
    io._RUN_DIGEST.clear()
    assert io.run_digest(root) == d0
    with open(root / "seepage" / "coupling.py", "a") as f:
        f.write("\n# edited\n")
    io._RUN_DIGEST.clear()
    assert io.run_digest(root) != d0
