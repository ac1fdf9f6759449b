"""The grace-period study (leakdem.studies.grace_period) measures a stop: on a stand-in for
`leakdem case` that writes a checkpoint on SIGTERM and exits 143 after a known delay, it
reads the status, the checkpoint's size and a time no shorter than the delay."""
import sys
import textwrap

import h5py
import numpy as np
import pytest

from leakdem.studies import grace_period as gp

STAND_IN = textwrap.dedent("""
    import signal, sys, time, pathlib
    import h5py, numpy as np
    work = pathlib.Path(sys.argv[1]) / "work"
    work.mkdir(parents=True, exist_ok=True)
    delay = float(sys.argv[2])
    def stop(signum, frame):
        time.sleep(delay)
        with h5py.File(work / "checkpoint_000000000042.h5", "w") as f:
            f.create_group("state/engine").attrs["time"] = 1.25
            f["state/particles/x"] = np.zeros(250_000)
        sys.exit(143)
    signal.signal(signal.SIGTERM, stop)
    print("running", flush=True)
    while True:
        time.sleep(0.05)
""")


def test_a_stop_is_timed_with_its_status_and_checkpoint(tmp_path):
    script = tmp_path / "stand_in.py"
    script.write_text(STAND_IN)
    work = tmp_path / "run"
    work.mkdir()
    row = gp.stop_once([sys.executable, str(script), str(work), "0.3"], work, after_s=1.0, timeout_s=30)
    assert row["status"] == 143
    assert 0.3 <= row["stop_s"] < 10
    assert row["checkpoint_mb"] == pytest.approx(250_000 * 8 / 1e6, rel=0.05)
    assert row["t_sim"] == 1.25
    assert row["rewrite_s"] > 0


def test_a_run_that_ends_before_the_signal_is_reported_so(tmp_path):
    row = gp.stop_once([sys.executable, "-c", "pass"], tmp_path, after_s=20, timeout_s=30)
    assert row["status"] == 0 and row["note"] == "ended before the signal"


def test_the_rewrite_copies_every_dataset(tmp_path):
    src, dst = tmp_path / "a.h5", tmp_path / "b.h5"
    with h5py.File(src, "w") as f:
        f.attrs["format"] = "x"
        f["state/particles/x"] = np.arange(10.0)
        f["state/engine/hist"] = np.ones((3, 2))
    assert gp.rewrite_seconds(src, dst) >= 0
    with h5py.File(dst) as f:
        assert f.attrs["format"] == "x"
        assert np.array_equal(f["state/particles/x"][()], np.arange(10.0))
        assert f["state/engine/hist"].shape == (3, 2)


def test_bad_settings_are_refused_by_name(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        gp.main(["--config", str(tmp_path / "missing.yaml")])
    assert e.value.code == 2 and "--config" in capsys.readouterr().err
    cfg = tmp_path / "c.yaml"
    cfg.write_text("particles: {particle_scale: 3}\n")
    bed = tmp_path / "bed.h5"
    bed.write_text("")
    with pytest.raises(SystemExit):
        gp.main(["--config", str(cfg), "--bed", str(bed), "--after", "-1"])
    assert "--after" in capsys.readouterr().err


def test_the_disks_and_scale_come_from_the_bed_artefact(tmp_path):
    # A bed at scale 5 (not the default's 3): the study reads what the artefact records.
    import json
    bed = tmp_path / "bed.h5"
    with h5py.File(bed, "w") as f:
        f["particles/id"] = np.arange(5869)
        f.attrs["config_json"] = json.dumps({"particles": {"particle_scale": 5.0}})
    assert gp.bed_facts(bed) == (5869, 5.0)
