"""The studies' registry (leakdem.studies): one entry per study, `leakdem study NAME`, its
run outputs collected into docs/runs/, and a study target that reruns only when an artefact
it reads changes."""
import os
import time

import pytest

from conftest import REPO, job_counts, run_snakemake
from leakdem.cli import main
from leakdem.studies import STUDIES, collect, run_outputs, study


def test_every_study_has_a_command_outputs_and_pages_that_exist():
    for s in STUDIES.values():
        assert s.outputs and s.pages and s.code
        assert s.command or s.note, s.name
        for page in s.pages:
            assert (REPO / "docs" / "manual" / f"{page}.md").is_file(), (s.name, page)
        for part in s.command:
            if part.startswith("benchmarks/"):
                assert (REPO / part).is_file(), (s.name, part)
    names = [o.name for _, o in run_outputs()]
    assert len(names) == len(set(names)), "a run output belongs to one study"


def test_the_verify_study_names_every_scene_of_the_gallery():
    from leakdem.studies.registry import VERIFY_SCENES
    from leakdem.verify import SCENES
    assert VERIFY_SCENES == tuple(SCENES)


def test_a_study_is_found_by_name_or_alias_and_a_wrong_name_is_refused(capsys):
    assert study("change_ladder") is STUDIES["change-ladder"]
    assert main(["study", "ladder", "--dry-run"]) == 0
    assert capsys.readouterr().out.strip() == "snakemake -j2 ladder"
    assert main(["study", "no-such-study"]) == 2
    assert main(["study", "sleep"]) == 2  # a removed option's record is history, not a study


def test_collect_copies_what_has_been_made_and_names_what_has_not(tmp_path):
    (tmp_path / "docs" / "runs").mkdir(parents=True)
    made = tmp_path / "results" / "default" / "ladder" / "ladder.md"
    made.parent.mkdir(parents=True)
    made.write_text("# a ladder\n")
    lines = []
    copied, missing = collect(tmp_path, log=lines.append)
    assert copied == ["ladder.md"] and (tmp_path / "docs/runs/ladder.md").read_text() == "# a ladder\n"
    assert "claims_default.md" in missing
    assert any("study reproduction" in ln and "make reproduce" in ln for ln in lines)


def test_a_study_target_reruns_only_when_an_artefact_it_reads_changes(workflow_copy, fake_cli_env):
    cwd, env = workflow_copy, fake_cli_env
    run_snakemake(cwd, "-j2", "pfc_circles", env=env)
    assert job_counts(run_snakemake(cwd, "-n", "pfc_circles", env=env).stdout) == {}
    case = cwd / "results" / "default" / "cases" / "W0.15_gwl0_r3.h5"
    case.write_text(case.read_text() + " rewritten")  # new content (a touch alone is no change)
    later = time.time() + 5
    os.utime(case, (later, later))
    # the dry case of one packing rewritten: the study, and nothing upstream of it
    assert job_counts(run_snakemake(cwd, "-n", "pfc_circles", env=env).stdout) == {"pfc_circles": 1}
