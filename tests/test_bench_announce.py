"""`leakdem bench` (and `make bench`) announce the bed they build first, with its size
and expected time, and say nothing when the bed is cached."""
from pathlib import Path

from leakdem import bench
from leakdem.config import SceneConfig


def test_bed_generation_is_announced_with_size_and_time(tmp_path, monkeypatch):
    monkeypatch.setattr(bench, "generate_bed", lambda cfg: (None, {}))
    monkeypatch.setattr(bench, "write_bed", lambda path, sim, cfg, report: Path(path).write_text("bed"))
    said = []
    path = bench.bed_for_scale(1.0, tmp_path, announce=said.append)
    assert path.exists() and len(said) == 2
    first = said[0]
    assert "particle_scale 1" in first and "146," in first and "min" in first and str(tmp_path) in first
    said.clear()
    bench.bed_for_scale(1.0, tmp_path, announce=said.append)  # cached: silent
    assert said == []


def test_expected_size_and_time_follow_the_scale():
    n1 = bench.expected_particles(SceneConfig.from_dict({"particles": {"particle_scale": 1.0}}))
    n2 = bench.expected_particles(SceneConfig.from_dict({"particles": {"particle_scale": 2.0}}))
    assert 140_000 < n1 < 150_000 and abs(n1 / n2 - 4.0) < 1e-9  # measured: 145,967 disks
    t1 = bench.expected_bed_seconds(SceneConfig.from_dict({"particles": {"particle_scale": 1.0}}))
    assert 8 * 60 < t1 < 15 * 60  # measured 622 s
