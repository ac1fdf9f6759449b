"""The two jamming studies (leakdem.studies.jamming_width, leakdem.studies.crown_jam): their
pure functions on synthetic rows, the provenance columns and header of what they write,
and their command lines. Nothing here runs a simulation."""
from __future__ import annotations

import csv
import math
import subprocess
import sys

import h5py
import pytest

from conftest import REPO
from leakdem.io import run_output_fields
from leakdem.studies import crown_jam, jamming_width

Z = 1.96
FIELDS = {"date": "2026-01-02", "revision": "abc1234", "machine": "2 cores, Some CPU"}


def wilson_formula(k, n, z=Z):
    """The Wilson score interval written out: (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)."""
    p = k / n
    mid = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return ((mid - half) / (1 + z * z / n), (mid + half) / (1 + z * z / n))


# ------------------------------------------------------------------ Wilson interval

def test_wilson_interval_of_none_and_all_of_five():
    # k = 0: the upper bound is (z^2/n) / (1 + z^2/n) = 0.76832 / 1.76832 = 0.434491...
    lo, hi = crown_jam.wilson(0, 5)
    assert lo == 0.0
    assert hi == pytest.approx(0.4345, abs=1e-4)
    assert (lo, hi) == pytest.approx(wilson_formula(0, 5), abs=1e-12)
    # k = n: the mirror image, 1 - 0.4345
    lo, hi = crown_jam.wilson(5, 5)
    assert hi == 1.0
    assert lo == pytest.approx(0.5655, abs=1e-4)
    assert (lo, hi) == pytest.approx(wilson_formula(5, 5), abs=1e-12)
    # an inner value (2 of 5: 0.1176-0.7693, the published Wilson interval) and no runs
    assert crown_jam.wilson(2, 5) == pytest.approx((0.1176, 0.7693), abs=1e-4)
    assert all(math.isnan(v) for v in crown_jam.wilson(0, 0))


# ------------------------------------------------------------------ summarise / jam_stop_ratio

def _run(ratio, seed, verdict, mass=1.0):
    return {"ratio": ratio, "seed": seed, "verdict": verdict, "eroded_mass": mass, "eroded_fraction": mass / 100,
            "rate_last_third": 0.0 if verdict != "flowing" else mass}


def test_summarise_counts_jams_per_ratio_and_the_stop_is_the_first_ratio_never_jammed_above():
    runs = [_run(4, 1, "jammed", 2.0), _run(4, 2, "jammed", 4.0),
            _run(6, 1, "jammed"), _run(6, 2, "drained"),
            _run(8, 1, "flowing", 10.0), _run(8, 2, "flowing", 30.0),
            _run(10, 1, "flowing"), _run(10, 2, "drained")]
    rows = jamming_width.summarise(runs)
    assert [r["ratio"] for r in rows] == [4, 6, 8, 10]
    assert [r["verdict"] for r in rows] == ["jammed", "mixed 1/2", "flowing", "flowing"]
    assert [r["jammed_runs"] for r in rows] == [2, 1, 0, 0]
    assert rows[0]["eroded_mass"] == pytest.approx(3.0) and rows[2]["eroded_mass"] == pytest.approx(20.0)
    assert jamming_width.jam_stop_ratio(rows) == 8


def test_a_jam_at_a_wider_ratio_moves_the_stop_past_it():
    runs = [_run(4, 1, "jammed"), _run(8, 1, "flowing"), _run(10, 1, "jammed"), _run(12, 1, "flowing")]
    rows = jamming_width.summarise(runs)
    # 8 flowed, but 10 jammed on a bed: jamming stops only from 12
    assert jamming_width.jam_stop_ratio(rows) == 12
    # every ratio jammed at least once: no stop
    assert jamming_width.jam_stop_ratio(jamming_width.summarise([_run(4, 1, "jammed"), _run(8, 1, "jammed")])) is None


# ------------------------------------------------------------------ parse_pipe

def test_parse_pipe_reads_same_and_two_coefficients():
    assert crown_jam.parse_pipe("same") is None
    assert crown_jam.parse_pipe("mu=0.3,mu_r=0.1") == (0.3, 0.1)
    assert crown_jam.parse_pipe("mu_r=0,mu=0.25") == (0.25, 0.0)


@pytest.mark.parametrize("text", ["", "Same", "mu=0.3", "mu=0.3,mu_r=", "mu=a,mu_r=0.1", "friction=0.3,mu_r=0.1",
                                  "mu=0.3;mu_r=0.1", "mu=0.3,mu_r=0.1,mu=0.2", "mu=-0.1,mu_r=0", "mu=nan,mu_r=0",
                                  "mu=0.3,mu_r=0.1,k=2"])
def test_parse_pipe_refuses_bad_text_naming_the_form(text):
    with pytest.raises(ValueError) as err:
        crown_jam.parse_pipe(text)
    assert repr(text) in str(err.value) and "'same' or 'mu=<a>,mu_r=<b>'" in str(err.value)


def test_a_bad_pipe_is_a_usage_error_before_anything_is_written(tmp_path, capsys):
    out = tmp_path / "jam"
    with pytest.raises(SystemExit) as ex:
        crown_jam.main(["--pipe", "mu=0.3", "--out", str(out), "--profile", str(tmp_path / "none.yaml")])
    assert ex.value.code == 2
    assert "expected 'same' or 'mu=<a>,mu_r=<b>'" in capsys.readouterr().err
    assert not out.exists()


# ------------------------------------------------------------------ what they write

def _read(path):
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


def test_jamming_width_csvs_end_in_date_revision_machine(tmp_path):
    runs = []
    for ratio, verdict in ((4.0, "jammed"), (8.0, "flowing")):
        r = {"ratio": ratio, "seed": 1, "width_m": 0.03 * ratio, "eroded_count": 3, "eroded_mass": 1.5,
             "eroded_fraction": 0.01, "rate_last_third": 0.0, "column_start": 10, "column_end": 9,
             "verdict": verdict, "cpu_s": 1.0, "series_t": [0.0, 0.5], "series_m": [0.0, 1.5]}
        runs.append(r)
    rows = jamming_width.summarise(runs)
    paths = jamming_width.write_csvs(tmp_path, runs, rows, jamming_width.jam_stop_ratio(rows), FIELDS)
    assert [p.name for p in paths] == ["jamming.csv", "jamming_runs.csv", "jamming_series.csv"]
    expect = {"jamming.csv": jamming_width.KEYS + ["jam_stops_at"], "jamming_runs.csv": jamming_width.RUN_KEYS,
              "jamming_series.csv": ["ratio", "seed", "t_s", "eroded_mass_kg_per_m"]}
    for p in paths:
        table = _read(p)
        assert table[0] == expect[p.name] + ["date", "revision", "machine"], p.name
        assert len(table) > 2
        assert all(line[-3:] == [FIELDS["date"], FIELDS["revision"], FIELDS["machine"]] for line in table[1:]), p.name
    assert [line[-4] for line in _read(paths[0])[1:]] == ["8.0", "8.0"]  # jam_stops_at before the new columns
    # without fields given: this machine's, as run_output_header writes them
    jamming_width.write_csvs(tmp_path, runs, rows, None)
    now = run_output_fields()
    assert {tuple(r[k] for k in ("date", "revision", "machine"))
            for r in csv.DictReader(open(tmp_path / "jamming_runs.csv"))} == {(now["date"], now["revision"], now["machine"])}


def _jam_row(seed, verdict, revision="abc1234"):
    row = {k: "0" for k in crown_jam.COLUMNS}
    row.update({"scale": "3", "material": "table2", "pipe": "same", "W_paper_m": "0.15", "gwl_m": "0", "seed": str(seed),
                "window_s": "0.5", "W_over_d": "10", "verdict": verdict, "eroded_last_half": "0" if verdict == "jammed" else "40",
                "eroded_mass_kg_per_m": "12" if verdict == "jammed" else "250"})
    row.update({**FIELDS, "revision": revision})
    return row


def test_crown_jam_csv_gets_the_columns_and_an_older_file_is_carried_over(tmp_path):
    cols = crown_jam.COLUMNS + crown_jam.PROVENANCE
    new = tmp_path / "jam.csv"
    crown_jam.open_append(new, cols).close()
    assert _read(new) == [cols]
    # a file of the study before the provenance columns: rewritten with them, its rows kept
    old = tmp_path / "old.csv"
    with open(old, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(crown_jam.COLUMNS)
        w.writerow([_jam_row(1, "jammed")[k] for k in crown_jam.COLUMNS])
    fh = crown_jam.open_append(old, cols)
    csv.DictWriter(fh, fieldnames=cols).writerow(_jam_row(2, "flowing"))
    fh.close()
    rows = crown_jam.read_rows(old)
    assert list(rows[0]) == cols
    assert [r["seed"] for r in rows] == ["1", "2"]
    assert [r["revision"] for r in rows] == ["", "abc1234"] and rows[1]["machine"] == FIELDS["machine"]
    # resume reads the key whatever the extra columns
    assert {crown_jam.key_of(r) for r in rows} == {(3.0, "table2", "same", 0.0, 0.0, 0.15, 0.0, s, 0.5)
                                                    for s in (1, 2)}
    # a file of another study is refused
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="lacks scale"):
        crown_jam.open_append(other, cols)
    assert other.read_text() == "a,b\n1,2\n"


def test_a_series_file_of_before_the_choices_gets_their_columns_blank(tmp_path):
    # jam_series.csv keys each run by its setting; one written before the wall and radii
    # columns is carried over with them blank (its runs' setting is not known), while a
    # runs table lacking them is still refused.
    cols = crown_jam.SERIES_COLUMNS + crown_jam.PROVENANCE
    old_cols = [c for c in crown_jam.SERIES_COLUMNS if c not in crown_jam.SERIES_ADDED]
    old = tmp_path / "jam_series.csv"
    with open(old, "w", newline="") as fh:
        csv.writer(fh).writerows([old_cols, ["3", "table2", "same", "0.15", "0", "1", "0.1", "2.5"]])
    crown_jam.open_append(old, cols, crown_jam.PROVENANCE + crown_jam.SERIES_ADDED).close()
    (row,) = crown_jam.read_rows(old)
    assert list(row) == cols and row["wall_m"] == row["locked_in"] == "" and row["t_s"] == "0.1"
    runs = tmp_path / "jam.csv"
    runs.write_text(",".join(c for c in crown_jam.COLUMNS if c != "wall_m") + "\n")
    with pytest.raises(ValueError, match="lacks wall_m"):
        crown_jam.open_append(runs, crown_jam.COLUMNS + crown_jam.PROVENANCE)


def test_jam_md_opens_with_the_run_output_header(tmp_path):
    rows = [_jam_row(1, "jammed", "1111111aaaa"), _jam_row(2, "flowing", "2222222bbbb")]
    cal = tmp_path / "calibration.h5"
    with h5py.File(cal, "w") as f:
        f.attrs["git_revision"] = "3333333cccc"
    revs = crown_jam.artefact_revisions(rows, tmp_path, cal)
    assert revs == ["1111111aaaa", "2222222bbbb", "3333333cccc"]
    md = tmp_path / "jam.md"
    crown_jam.write_md(rows, md, "A note.", "python -m leakdem.studies.crown_jam --scales 3", revs)
    lines = md.read_text().splitlines()
    assert lines[0] == "# Crown-opening jam probability" and lines[1] == ""
    now = run_output_fields()
    assert lines[2:7] == [f"- date: {now['date']}",
                          f"- revision: {now['revision']} (this output); artefacts computed at 1111111, 2222222, 3333333",
                          f"- machine: {now['machine']}", "- command: `python -m leakdem.studies.crown_jam --scales 3`", ""]
    assert lines[7] == "A note."
    table = [ln for ln in lines if ln.startswith("| 3 |")]
    assert len(table) == 1 and "| 1/2 | 0.50 | 0.09-0.91 |" in table[0]


def test_the_beds_not_the_settings_are_the_independent_draws():
    # Seed 1 jams at both openings, seed 2 at neither: 2 of 4 runs jammed, but 1 of 2 beds,
    # and the interval is the beds' (Wilson at n = 2), not the runs' (n = 4).
    rows = [_jam_row(1, "jammed"), {**_jam_row(1, "jammed"), "W_paper_m": "0.17"},
            _jam_row(2, "flowing"), {**_jam_row(2, "flowing"), "W_paper_m": "0.17"}]
    (line,) = [ln for ln in crown_jam.per_bed_lines(rows) if ln.startswith("- ")]
    lo, hi = wilson_formula(1, 2)
    assert line == (f"- scale 3, table2: 1 of 2 beds jammed at one setting or more (Wilson 95 % {lo:.2f}-{hi:.2f}; "
                    "seeds 1); 2 of 4 runs jammed")
    assert f"{lo:.2f}-{hi:.2f}" != "{:.2f}-{:.2f}".format(*wilson_formula(2, 4))


def test_the_choices_run_one_at_a_time_against_the_reference():
    got = crown_jam.one_at_a_time(["same", "mu=0,mu_r=0"], [0.0, 0.1], [1.0, 0.999, 1.002])
    assert got == [("same", 0.0, 1.0), ("mu=0,mu_r=0", 0.0, 1.0), ("same", 0.1, 1.0),
                   ("same", 0.0, 0.999), ("same", 0.0, 1.002)]  # 5 settings, not the 12 of a full product
    assert crown_jam.one_at_a_time(["same"], [0.0], [1.0]) == [("same", 0.0, 1.0)]
    assert crown_jam.one_at_a_time(["same", "same"], [0.0], [1.0]) == [("same", 0.0, 1.0)]  # no setting twice


# ------------------------------------------------------------------ command lines

@pytest.mark.parametrize("module, option", [("crown_jam", "--locked-in"), ("jamming_width", "--ratios")])
def test_the_module_runs_with_help(module, option):
    proc = subprocess.run([sys.executable, "-m", f"leakdem.studies.{module}", "--help"], cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert f"python -m leakdem.studies.{module}" in proc.stdout and option in proc.stdout


def test_the_moved_scripts_are_gone_from_benchmarks():
    assert not (REPO / "benchmarks" / "bench_jamming.py").exists()
    assert not (REPO / "benchmarks" / "bench_crown_jam.py").exists()
