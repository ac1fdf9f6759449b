"""Every write fails safe.

A full disk (simulated: a write or the flush before the rename raises ENOSPC) during an
artefact or checkpoint write leaves no partial file, keeps the file that was there and
the previous checkpoint, and ends the command with status 4 and a message naming the
path; a checkpoint cut short is skipped for the one before it; an output folder that
cannot be written is refused before any work (status 2).
"""
from __future__ import annotations

import errno
import os
from pathlib import Path

import h5py
import pytest

from leakdem.cli import EXIT_BAD_INPUT, EXIT_OK, EXIT_WRITE_FAILED, main
from leakdem.errors import InstabilityError
from leakdem.scenes.case import CaseRun

from test_signals import assert_same_artefact, one_revision  # noqa: E402,F401  (this folder is on sys.path)

ENOSPC = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def _leftovers(folder: Path):
    """Temporary files of interrupted writes."""
    return sorted(p.name for p in folder.rglob("*") if p.name.endswith(".tmp") or ".tmp." in p.name)


@pytest.fixture(scope="module")
def setup(tiny, tmp_path_factory):
    root = tmp_path_factory.mktemp("diskfull")
    cfg = tiny.config_file("diskfull.yaml", duration=0.06)
    argv = ["-q", "case", "--config", str(cfg), "--bed", str(tiny.bed), "--case", "dry", "--auto-resume"]
    ref = root / "ref.h5"
    assert main(argv + ["--out", str(ref), "--work-dir", str(root / "ref.work")]) == EXIT_OK
    return argv, ref


def _full_disk_at_fsync(monkeypatch, when):
    """``os.fsync`` of a file whose final name satisfies ``when(name, count)`` raises ENOSPC
    (the data did not fit: what a full disk reports at the flush)."""
    real = os.fsync
    seen = []

    def fsync(fd):
        try:
            name = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            name = ""
        base = Path(name).name
        if base.endswith(".tmp"):
            seen.append(base)
            if when(base, len(seen)):
                raise ENOSPC
        return real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    return seen


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc/self/fd")
def test_a_full_disk_at_a_checkpoint_keeps_the_previous_one(setup, tmp_path, monkeypatch, caplog):
    argv, ref = setup
    out = tmp_path / "case.h5"
    work = tmp_path / "case.work"
    _full_disk_at_fsync(monkeypatch, lambda name, n: name.startswith(".checkpoint_") and n == 3)
    with caplog.at_level("ERROR"):
        assert main(argv + ["--out", str(out)]) == EXIT_WRITE_FAILED
    monkeypatch.undo()
    kept = sorted(work.glob("checkpoint_*.h5"))
    assert len(kept) == 2 and _leftovers(tmp_path) == [] and not out.exists()
    msg = [r.getMessage() for r in caplog.records if r.levelname == "ERROR"][-1]
    # write failed: <work>/checkpoint_<step>.h5 could not be written (No space left on device); no partial
    # checkpoint is left; the previous checkpoint <work>/checkpoint_<step>.h5 is kept: ...
    assert msg.startswith(f"write failed: {work}/checkpoint_") and "could not be written (No space left on device)" in msg
    assert f"the previous checkpoint {kept[-1]} is kept" in msg and "--auto-resume" in msg
    failed = Path(msg.split("write failed: ")[1].split(" could not")[0])
    assert not failed.exists() and failed > kept[-1]
    for ck in kept:  # both are whole
        with h5py.File(ck) as f:
            assert f.attrs["kind"] == "leakdem-case-checkpoint" and "state/particles/x" in f
    # Room again: the same command resumes from the kept checkpoint, to the same artefact.
    with caplog.at_level("INFO"):
        assert main(argv + ["--out", str(out)]) == EXIT_OK
    assert f"resumed from {kept[-1].name}" in caplog.text
    assert_same_artefact(ref, out)


def test_a_full_disk_during_the_artefact_keeps_the_old_one_and_the_checkpoints(setup, tmp_path, monkeypatch,
                                                                              caplog):
    argv, ref = setup
    out = tmp_path / "case.h5"
    out.write_bytes(b"an earlier artefact")
    import leakdem.artefacts.case as layout
    real = layout.write_dataset
    calls = []

    def write_dataset(*a, **k):  # the disk fills up half-way through the artefact
        calls.append(a[1])
        if len(calls) == 3:
            raise ENOSPC
        return real(*a, **k)

    monkeypatch.setattr(layout, "write_dataset", write_dataset)
    with caplog.at_level("ERROR"):
        assert main(argv + ["--out", str(out)]) == EXIT_WRITE_FAILED
    monkeypatch.undo()
    msg = [r.getMessage() for r in caplog.records if r.levelname == "ERROR"][-1]
    assert msg.startswith(f"write failed: {out} could not be written (No space left on device); "
                          f"the previous file there is kept; the case's checkpoints stay in {out.with_suffix('.work')}")
    assert out.read_bytes() == b"an earlier artefact" and _leftovers(tmp_path) == []
    kept = sorted(out.with_suffix(".work").glob("checkpoint_*.h5"))
    assert len(kept) == 2
    assert main(argv + ["--out", str(out)]) == EXIT_OK
    assert_same_artefact(ref, out)
    assert not list(out.with_suffix(".work").glob("checkpoint_*.h5"))


def _die_after_checkpoints(monkeypatch, n):
    save = CaseRun._save_checkpoint
    steps = []

    def save_then_die(self, sim, *args):
        save(self, sim, *args)
        steps.append(sim.step)
        if len(steps) == n:
            raise InstabilityError(f"stand-in for a job killed at step {sim.step}", step=sim.step)

    monkeypatch.setattr(CaseRun, "_save_checkpoint", save_then_die)
    return steps


@pytest.mark.parametrize("resume", ["--auto-resume", "--resume"])
def test_a_truncated_newest_checkpoint_is_skipped_for_the_one_before(setup, tmp_path, monkeypatch, caplog, resume):
    argv, ref = setup
    argv = [a for a in argv if a != "--auto-resume"] + [resume]
    out = tmp_path / "case.h5"
    work = out.with_suffix(".work")
    steps = _die_after_checkpoints(monkeypatch, 3)
    assert main(argv + ["--out", str(out)]) == 3
    monkeypatch.undo()
    kept = sorted(work.glob("checkpoint_*.h5"))
    assert [c.name for c in kept] == [f"checkpoint_{s:012d}.h5" for s in steps[-2:]]  # two are kept
    newest = kept[-1]
    size = newest.stat().st_size
    with open(newest, "r+b") as f:  # a crash (or a full disk) cut the file in half
        f.truncate(size // 2)
    caplog.clear()
    with caplog.at_level("INFO"):
        assert main(argv + ["--out", str(out)]) == EXIT_OK
    text = caplog.text
    assert f"checkpoint {newest} cannot be read" in text and "skipped for the one before it" in text
    assert f"resumed from {kept[0].name}" in text
    assert_same_artefact(ref, out)


def test_an_output_folder_that_cannot_be_written_is_refused_before_any_work(tiny, tmp_path, caplog):
    """Tests may run as root, whom file modes do not stop: the folders here cannot be
    written by anyone (a path under a regular file), and the check creates a real file."""
    plain = tmp_path / "results"
    plain.write_text("a file where the results folder should be")
    cfg = tiny.config_file("refuse.yaml")
    missing_bed = tmp_path / "no-such-bed.h5"  # would fail later: the output is refused first
    for argv, option, path in [
        (["case", "--config", str(cfg), "--bed", str(missing_bed), "--case", "dry", "--out", str(plain / "c.h5")],
         "--out", plain / "c.h5"),
        (["case", "--config", str(cfg), "--bed", str(missing_bed), "--case", "dry", "--out", str(tmp_path / "c.h5"),
          "--work-dir", str(plain / "w")], "--work-dir", plain / "w"),
        (["bed", "--config", str(cfg), "--out", str(plain / "sub" / "bed.h5")], "--out", plain / "sub" / "bed.h5"),
        (["shear", "--config", str(cfg), "--out", str(plain / "s.h5")], "--out", plain / "s.h5"),
    ]:
        caplog.clear()
        with caplog.at_level("ERROR"):
            assert main(argv) == EXIT_BAD_INPUT
        assert (f"bad input: {option} = '{path}' is not allowed: expected a path in a folder leakdem can write "
                f"into ({plain} is a file, not a folder); nothing was run") in caplog.text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="file modes do not stop root")
def test_a_read_only_folder_is_refused(tiny, tmp_path, caplog):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with caplog.at_level("ERROR"):
            assert main(["bed", "--config", str(tiny.config_file("ro.yaml")), "--out", str(ro / "b.h5")]) \
                == EXIT_BAD_INPUT
        assert f"creating a file in {ro} failed: Permission denied" in caplog.text
    finally:
        ro.chmod(0o700)
