"""`leakdem bench --json FILE` (what `make bench` keeps as docs/runs/bench.json): the records
with the date, revision, machine and command, in the form the manual's run outputs read."""
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "docs" / "manual" / "_ext"))
import runoutput  # noqa: E402

from leakdem.cli import _write_bench_json  # noqa: E402


def test_the_bench_run_output_names_its_run_and_the_manual_reads_it(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["leakdem", "bench", "--scale", "2", "--json", "x.json"])
    recs = [{"name": "static", "n_particles": 36487, "threads": 1, "particle_steps_per_s": 1.0e7}]
    path = tmp_path / "runs" / "bench.json"
    _write_bench_json(path, recs)
    data = json.loads(path.read_text())
    assert data["records"] == recs and data["command"] == "leakdem bench --scale 2 --json x.json"
    own = runoutput.carried_provenance(path)
    assert set(own) >= {"date", "revision", "machine", "command"}
    assert runoutput._records(runoutput._json(path)) == recs
