"""Two Snakemake runs on one results folder: the second is refused by Snakemake's lock.

The first run holds the lock while its job runs (a stand-in ``leakdem`` that waits); a
second real run (not a dry run) of the same profile and target is refused at once with
Snakemake's own message and a non-zero status, and writes nothing; once the first is
gone (ended by SIGTERM, as a scheduler would), the lock is released and a run goes on.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

from conftest import SNAKEMAKE, run_snakemake

LOCK_MESSAGE = "Error: Directory cannot be locked."
TARGET = "results/smoke/shear/sigma_50000.h5"

SLOW_CLI = textwrap.dedent('''\
    #!{python}
    """Stand-in for leakdem: says it started, then waits to be killed (no output)."""
    import pathlib, sys, time
    pathlib.Path("{marker}").write_text(" ".join(sys.argv[1:]))
    time.sleep(120)
    ''')


def test_a_second_snakemake_on_the_same_profile_is_refused(workflow_copy, tmp_path):
    cwd = workflow_copy
    bindir = tmp_path / "slowbin"
    bindir.mkdir()
    marker = tmp_path / "started"
    exe = bindir / "leakdem"
    exe.write_text(SLOW_CLI.format(python=sys.executable, marker=marker))
    exe.chmod(0o755)
    env = dict(os.environ, PATH=f"{bindir}{os.pathsep}{os.path.dirname(SNAKEMAKE)}{os.pathsep}"
                                f"{os.environ.get('PATH', '')}")
    args = ["-j1", TARGET, "--configfile", "config/smoke.yaml"]
    first = subprocess.Popen([SNAKEMAKE, *args], cwd=cwd, env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not marker.exists():  # the first run has planned, locked and started its job
            assert first.poll() is None, first.stdout.read()[-3000:]
            assert time.monotonic() < deadline, "the first run never started its job"
            time.sleep(0.2)
        assert list((cwd / ".snakemake" / "locks").glob("*.lock"))
        t0 = time.monotonic()
        second = run_snakemake(cwd, *args, env=env, check=False, timeout=120)
        refused_in = time.monotonic() - t0
        out = second.stdout + second.stderr
        assert second.returncode != 0, out[-3000:]
        assert LOCK_MESSAGE in out and "--unlock" in out, out[-3000:]
        assert not (cwd / TARGET).exists()
        print(f"second run refused in {refused_in:.1f} s: {out[out.index(LOCK_MESSAGE):][:400]!r}")
    finally:
        os.killpg(first.pid, signal.SIGTERM)  # as a scheduler ends a job
        first.communicate(timeout=60)
    # The lock went with the first run (Snakemake removes it when ended by SIGTERM).
    assert not list((cwd / ".snakemake" / "locks").glob("*.lock"))
