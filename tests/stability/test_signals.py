"""SIGTERM and SIGINT end a run cleanly.

A case stops at its next safe step after the signal, writes a checkpoint of that step and
exits with 143 (SIGTERM) or 130 (SIGINT); the same command with --auto-resume continues
from it and writes an artefact whose every dataset equals, bit for bit, that of a run
never stopped (attributes too, but the wall-clock and provenance ones). Bed, shear and calibrate keep no
checkpoint: they stop between two kernel calls with the same statuses and write nothing.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from leakdem import interrupt
from leakdem.cli import EXIT_OK, EXIT_SIGINT, EXIT_SIGTERM, main
from leakdem.dem import Simulation
from leakdem.scenes.case import CaseRun

REPO = Path(__file__).resolve().parents[2]
# Attributes that hold wall-clock time or memory, or provenance (which code, which
# versions): the only ones two runs may differ in.
WALL_CLOCK = {"wall_seconds", "timings_json", "peak_rss_mb"}
PROVENANCE = {"git_revision", "kernel_digest", "run_digest", "leakdem_version", "versions", "numba_threads"}
SEED = 20261222
# The revision every run here records: a commit made in the checkout while a test runs
# must not make its resumed run "of another source revision".
REVISION = "test-revision"


@pytest.fixture(autouse=True)
def one_revision():
    """(A monkeypatch of its own: the tests' ``monkeypatch.undo()`` leaves it in place.)"""
    import leakdem.io
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(leakdem.io, "git_revision", lambda: REVISION)
        yield


def contents(path) -> tuple[dict, dict]:
    """Every dataset (name -> array) and every attribute ((object, name) -> value) but the
    wall-clock and provenance ones."""
    data, attrs = {}, {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data[name] = obj[()]
            for k, v in obj.attrs.items():
                if k not in WALL_CLOCK | PROVENANCE:
                    attrs[(name, k)] = v
        visit("/", f)
        f.visititems(visit)
    return data, attrs


def assert_same_artefact(ref, other):
    d0, a0 = contents(ref)
    d1, a1 = contents(other)
    assert sorted(d0) == sorted(d1)
    differ = [k for k in d0 if d0[k].dtype != d1[k].dtype or d0[k].shape != d1[k].shape
              or not np.array_equal(d0[k], d1[k], equal_nan=d0[k].dtype.kind == "f")]
    assert differ == [], f"datasets that differ: {differ}"
    assert sorted(a0) == sorted(a1)
    bad = [k for k in a0 if not np.array_equal(np.asarray(a0[k]), np.asarray(a1[k]),
                                               equal_nan=np.asarray(a0[k]).dtype.kind == "f")]
    assert bad == [], f"attributes that differ: {bad}"
    return len(d0)


def _request_at(monkeypatch, step, signum=signal.SIGTERM):
    """A stop is requested at the end of the first kernel call that reaches ``step``, as a
    signal arriving then would; returns where it landed."""
    advance = Simulation._advance
    landed = []

    def advance_then_signal(self, n):
        done = advance(self, n)
        if not landed and self.step >= step:
            landed.append(self.step)
            interrupt.request(signum)
        return done

    monkeypatch.setattr(Simulation, "_advance", advance_then_signal)
    return landed


@pytest.fixture(scope="module")
def dry_reference(tiny, tmp_path_factory):
    root = tmp_path_factory.mktemp("signals")
    run = tiny.run(duration=0.1)
    ref = root / "ref.h5"
    cr = CaseRun(run, "dry", tiny.bed, ref, work_dir=root / "ref.work", progress=False)
    summary = cr.execute()
    return run, ref, summary, cr


def test_a_case_stopped_at_a_random_step_resumes_to_the_same_artefact(tiny, dry_reference, tmp_path,
                                                                      monkeypatch):
    run, ref, summary, cr0 = dry_reference
    n_total = summary["steps"]
    out_every = int(round(run.leakage.output_interval / cr0.sim.dt))
    rng = np.random.default_rng(SEED)
    target = int(rng.integers(1, n_total - out_every))
    out = tmp_path / "x.h5"
    landed = _request_at(monkeypatch, target)
    cr = CaseRun(run, "dry", tiny.bed, out, work_dir=tmp_path / "w", progress=False)
    with pytest.raises(interrupt.Interrupted) as info:
        cr.execute()
    monkeypatch.undo()
    interrupt.clear()
    (ck,) = [c for c in cr._checkpoints() if f"{cr.sim.step:012d}" in c.name]
    stopped = cr.sim.step
    assert info.value.signum == signal.SIGTERM and info.value.status == 143
    assert str(ck) in info.value.message and "--auto-resume" in info.value.message
    # It went on for less than one output interval after the signal, and the resumed run
    # starts where it stopped: no step is computed twice.
    delay = stopped - landed[0]
    assert 0 <= delay < out_every, (landed, stopped, out_every)
    assert not out.exists()
    cr2 = CaseRun(run, "dry", tiny.bed, out, work_dir=tmp_path / "w", progress=False)
    assert cr2.own_checkpoint() == ck
    cr2.execute(resume="auto")
    n = assert_same_artefact(ref, out)
    assert n > 50
    print(f"signal at step {landed[0]} (seeded target {target}), checkpoint at step {stopped}: "
          f"{delay} steps after the signal, {out_every} steps per output interval, 0 steps repeated; "
          f"{n} datasets equal")


def test_a_second_signal_stops_at_once():
    interrupt.clear()
    interrupt._handler(signal.SIGINT, None)
    assert interrupt.requested() == signal.SIGINT
    with pytest.raises(interrupt.Interrupted) as info:
        interrupt._handler(signal.SIGINT, None)
    assert info.value.immediate and info.value.status == 130
    interrupt.clear()


# The command run under a real signal: sent from a timer thread at a seeded random moment
# after the first kernel call; where the run stood then is printed for the test.
DRIVER = textwrap.dedent('''
    import json, os, signal, sys, threading
    import leakdem.io
    leakdem.io.git_revision = lambda: "test-revision"  # as the tests' own runs record
    from leakdem.cli import main
    from leakdem.dem import Simulation
    delay, signame, report = float(sys.argv[1]), sys.argv[2], sys.argv[3]
    advance = Simulation._advance
    state = {"step": 0, "signal_step": None, "timer": None}
    def send():
        state["signal_step"] = state["step"]
        os.kill(os.getpid(), getattr(signal, signame))
    def advance_and_count(self, n):
        if state["timer"] is None:
            state["timer"] = threading.Timer(delay, send)
            state["timer"].start()
        done = advance(self, n)
        state["step"] = self.step
        return done
    Simulation._advance = advance_and_count
    rc = main(sys.argv[4:])
    with open(report, "w") as f:
        json.dump({"signal_step": state["signal_step"], "steps_run": state["step"]}, f)
    sys.exit(rc)
''')


def _run_signalled(tmp_path, delay, signame, argv):
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    report = tmp_path / "report.json"
    proc = subprocess.run([sys.executable, str(driver), f"{delay:.3f}", signame, str(report), *argv],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert report.exists(), f"{proc.returncode}: {proc.stderr[-3000:]}"
    return proc, json.loads(report.read_text())


def test_sigterm_at_a_random_moment_of_a_wet_case_then_the_retry_resumes(tiny, tmp_path):
    cfg = tiny.config_file("signal_wet.yaml", duration=0.1)
    argv = ["case", "--config", str(cfg), "--bed", str(tiny.bed), "--case", "wet", "--auto-resume",
            "--threads", "1"]
    ref = tmp_path / "ref.h5"
    assert main(["-q", *argv, "--out", str(ref), "--work-dir", str(tmp_path / "ref.work")]) == EXIT_OK
    delay = float(np.random.default_rng(SEED).uniform(0.05, 0.5))  # s after the first kernel call
    out = tmp_path / "wet.h5"
    proc, where = _run_signalled(tmp_path, delay, "SIGTERM", [*argv, "--out", str(out)])
    assert proc.returncode == EXIT_SIGTERM == 143, proc.stderr[-3000:]
    assert "SIGTERM received: stopping at the next safe step" in proc.stderr
    assert "stopped by SIGTERM: case wet stopped at step" in proc.stderr
    assert not out.exists()
    (ck,) = sorted(out.with_suffix(".work").glob("checkpoint_*.h5"))[-1:]
    stopped = int(ck.stem.split("_")[1])
    assert str(ck) in proc.stderr
    with h5py.File(ref) as f:
        out_every = int(round(json.loads(f.attrs["config_json"])["leakage"]["output_interval"] / f.attrs["dt"]))
        n_total = int(f.attrs["steps"])
    assert where["signal_step"] is not None and where["signal_step"] <= stopped < n_total
    assert stopped - where["signal_step"] < out_every
    # The workflow's retry: the same command (the case rule passes --auto-resume).
    assert "--auto-resume" in (REPO / "workflow" / "rules" / "cases.smk").read_text()
    assert main(["-q", *argv, "--out", str(out)]) == EXIT_OK
    n = assert_same_artefact(ref, out)
    from leakdem._kernel_cache import DIGEST
    with h5py.File(out) as f:  # the kernels' digest, beside the git revision
        assert f.attrs["kernel_digest"] == DIGEST and f.attrs["git_revision"] == REVISION
    print(f"SIGTERM {delay:.3f} s after the first kernel call, at step {where['signal_step']}; checkpoint at "
          f"step {stopped} ({stopped - where['signal_step']} steps later; {out_every} steps per output "
          f"interval); resumed there, 0 steps repeated; {n} datasets equal")


def test_sigint_stops_a_bed_that_restarts_from_zero(tiny, tmp_path):
    cfg = tmp_path / "bed.yaml"
    cfg.write_text(yaml.safe_dump(tiny.raw))
    out = tmp_path / "bed.h5"
    delay = float(np.random.default_rng(SEED + 1).uniform(0.01, 0.3))
    proc, where = _run_signalled(tmp_path, delay, "SIGINT", ["bed", "--config", str(cfg), "--out", str(out)])
    assert proc.returncode == EXIT_SIGINT == 130, proc.stderr[-3000:]
    assert "stopped by SIGINT: bed stopped at step" in proc.stderr
    assert "the bed keeps no checkpoint, so the same command starts it again from zero" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bed.yaml", "driver.py", "report.json"]


@pytest.mark.parametrize("command", ["shear", "calibrate"])
def test_shear_and_calibrate_stop_cleanly(tiny, tmp_path, monkeypatch, command, caplog):
    raw = dict(tiny.raw, shear={"normal_stresses": [50000.0, 100000.0], "length_diameters": 24.0,
                                "height_diameters": 12.0, "max_displacement": 0.05, "rate_check": False},
               calibration={"max_trials": 2})
    cfg = tmp_path / "shear.yaml"
    cfg.write_text(yaml.safe_dump(raw))
    out = tmp_path / f"{command}.h5"
    _request_at(monkeypatch, 1)
    argv = [command, "--config", str(cfg), "--out", str(out)]
    if command == "shear":
        argv += ["--sigma-n", "50000"]
    with caplog.at_level("ERROR"):
        assert main(argv) == EXIT_SIGTERM
    assert "stopped by SIGTERM" in caplog.text and "keeps no checkpoint" in caplog.text
    assert not out.exists() and not list(tmp_path.glob(".*.tmp"))
    assert interrupt.requested() is None  # the command line's handling ends with the run
