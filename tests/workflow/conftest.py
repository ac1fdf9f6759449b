"""Fixtures for the workflow tests: a throw-away copy of the workflow, a stand-in CLI."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
SNAKEMAKE = str(BIN / "snakemake")

sys.path.insert(0, str(Path(__file__).resolve().parent))


def copy_workflow(dest: Path) -> Path:
    """The Snakefile, rules, schema and profiles (not results) in ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy(REPO / "Snakefile", dest / "Snakefile")
    shutil.copytree(REPO / "workflow", dest / "workflow", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(REPO / "config", dest / "config")
    return dest


def run_snakemake(cwd, *args, env=None, check=True, timeout=300):
    proc = subprocess.run([SNAKEMAKE, *args], cwd=cwd, capture_output=True, text=True, env=env,
                          timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed ({proc.returncode}):\n"
                             f"{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    return proc


def job_counts(output: str) -> dict:
    """The 'Job stats' table of a (dry) run as ``{rule: count}``; {} for nothing to do."""
    counts = {}
    lines = output.splitlines()
    for i, line in enumerate(lines):
        if line.strip().startswith("Job stats"):
            for row in lines[i + 3:]:
                parts = row.split()
                if len(parts) != 2 or parts[0] == "total":
                    break
                counts[parts[0]] = int(parts[1])
            break
    return counts


FAKE_CLI = textwrap.dedent('''\
    #!{python}
    """Stand-in for the leakdem CLI: writes empty outputs so the workflow's bookkeeping
    (rerun triggers, job planning) can be tested without simulating."""
    import sys
    from pathlib import Path
    argv = sys.argv[1:]
    outs = []
    for flag in ("--out", "--csv", "--md", "--plot", "--peak-location"):
        if flag in argv:
            outs.append(argv[argv.index(flag) + 1])
    if "--out-dir" in argv:
        from leakdem.report.figures import FIGURES
        d = Path(argv[argv.index("--out-dir") + 1])
        outs += [str(d / (n + ".png")) for n in FIGURES]
    for o in outs:
        Path(o).parent.mkdir(parents=True, exist_ok=True)
        Path(o).write_text(" ".join(argv))
    print("fake leakdem", " ".join(argv))
    ''')


@pytest.fixture
def workflow_copy(tmp_path):
    return copy_workflow(tmp_path / "wf")


@pytest.fixture
def fake_cli_env(tmp_path):
    """An environment whose ``leakdem`` is the stand-in above."""
    bindir = tmp_path / "fakebin"
    bindir.mkdir()
    exe = bindir / "leakdem"
    exe.write_text(FAKE_CLI.format(python=sys.executable))
    exe.chmod(0o755)
    env = dict(os.environ)
    env["PATH"] = f"{bindir}{os.pathsep}{BIN}{os.pathsep}{env.get('PATH', '')}"
    return env
