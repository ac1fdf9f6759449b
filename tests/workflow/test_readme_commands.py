"""The cheap commands of the README and the manual, parsed out of them and run as documented.

A documented command that breaks (a renamed option, a target swallowed by
``--configfile``, a help text that no longer parses, an example that no longer reads
an artefact) fails here. The commands come from the documents themselves, README.md and
every page of the manual (``docs/manual/**/*.md``, tutorial included): every line of a
```` ```bash ```` block, every inline code span that starts with ``snakemake``,
``leakdem``, ``make`` or ``python -m leakdem``, and the ``:command:`` of every
``{runoutput}`` block (the command a missing run output tells the reader to run);
editing any of them is covered.

What is run, in a throw-away copy of the workflow (so nothing is written in the tree):

- every ``snakemake ...`` command as a dry run: ``-n -j2`` in place of ``-jN``, ``time`` and
  ``--profile DIR`` dropped (the cluster executors submit to a batch system), ``FILE``
  read as ``config/smoke.yaml``; ``my-sweep.yaml`` is made the way the documents say
  (``cp config/config.yaml my-sweep.yaml``, then the ``profile:`` and ``sweep:`` of the
  first YAML block that starts with ``profile:``). A command a document says "fails" must
  fail, with the error the document names;
- every ``leakdem ... --help`` (and ``leakdem --help``);
- ``leakdem info ARTEFACT`` with and without ``--json`` on a fabricated case artefact;
- the ``python`` block (the h5py/pandas example) on a fabricated case artefact at the
  path it reads;
- ``make TARGET ...`` as ``make -n TARGET ...`` (the target and its knobs exist);
- ``python -m leakdem.docs`` as ``--check`` (the schema agrees with the package and the
  manual's configuration page builds the table from it);
- the cluster table's per-rule requests, checked against the dry runs' resources.

Not run (listed in ``NOT_RUN``): simulations, a running anchor's reading, installs (``leakdem bed/shear/calibrate/case/
bench/export/sweep/verify``; ``tests/verify`` runs ``leakdem verify --quick``; ``leakdem study``: ``tests/workflow/test_studies.py``), benchmark
scripts, the studies' modules (``python -m leakdem.studies.<name>``: they run simulations
or read a finished run's artefacts), ``make`` without ``-n``, ``pip``, ``git clone``, ``rm``).

The commands covered by the documents of this revision (``test_docstring_lists_the_commands``
keeps this list equal to what is parsed):

    snakemake -n
    snakemake -n --configfile config/smoke.yaml
    snakemake -n convergence
    snakemake -n sweep --configfile my-sweep.yaml
    snakemake -n --configfile config/paper.yaml
    snakemake -j2
    snakemake -j8
    snakemake -j2 --configfile config/smoke.yaml
    snakemake -j2 --configfile config/paper.yaml
    snakemake -j2 --configfile config/examples/shoulder_defect.yaml
    snakemake -j2 --configfile config/examples/two_layer.yaml
    snakemake -j2 convergence
    snakemake -j2 ladder
    snakemake -j2 change_ladder
    snakemake -j2 inflow_mesh
    snakemake -j2 shoulder_height
    snakemake -j2 pfc_circles
    snakemake -j2 default_run
    snakemake -j2 grace_period
    snakemake -j2 inlet
    snakemake -j2 mesh_convergence
    snakemake -j2 crown_jam
    snakemake -j2 crown_jam_choices
    snakemake -j2 jamming_width
    snakemake -j2 verify
    snakemake -j2 anchor
    snakemake -j2 sweep --configfile my-sweep.yaml
    snakemake -j2 --configfile my-sweep.yaml sweep   (documented as failing)
    snakemake -j2 --configfile FILE --config overwrite=true
    snakemake -j1 results/default/bed.h5
    snakemake -j2 results/disjoint_seeds/claims.csv --configfile config/studies/disjoint_seeds.yaml
    snakemake --unlock --configfile config/smoke.yaml
    snakemake --profile profiles/slurm --configfile config/paper.yaml
    snakemake --profile profiles/slurm sweep --configfile my-sweep.yaml
    snakemake --profile profiles/slurm -n
    snakemake --profile profiles/cluster-generic --configfile config/paper.yaml
    time snakemake -j2 --configfile config/smoke.yaml
    leakdem --help
    leakdem case --help
    leakdem info case2.h5 [--json]
    leakdem info ARTEFACT.h5
    leakdem info FILE
    leakdem model-reading --variant "axis, onset flux (default)=results/default" --variant "axis, fixed head=results/axis_head" --variant "crown, fixed head=results/crown_head"
    leakdem pfc-circles --folder results/default
    leakdem pfc-circles --folder results/crown_head --label "crown reading, fixed head"
    leakdem claims-compare --table seeds-1-5=results/default/claims.csv --table seeds-6-10=results/disjoint_seeds/claims.csv --out results/claims_seeds.md
    make test, make reproduce, make test PYTHON=python3.12, make reproduce CORES=8,
    make install, make install PYTHON=python3.13, make bench, make docs, make docs-figures,
    make docs-table
    python -m leakdem.docs
    the h5py/pandas example
"""
from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from conftest import BIN, REPO, SNAKEMAKE, copy_workflow

# The documents whose commands are run: the README, then every page of the manual.
DOCS = {"README.md": (REPO / "README.md").read_text()}
DOCS.update({p.relative_to(REPO).as_posix(): p.read_text()
             for p in sorted((REPO / "docs" / "manual").rglob("*.md")) if "_build" not in p.parts})
README = DOCS["README.md"]
LEAKDEM = str(BIN / "leakdem")
RUN_PREFIXES = ("snakemake", "leakdem", "make", "python -m leakdem", "cp ", "time snakemake")
# Documented but too costly or not local: simulations, installs, clones, removals.
NOT_RUN = ("leakdem bed", "leakdem shear", "leakdem calibrate", "leakdem case  --config", "leakdem case --config", "leakdem case  ...",
           "leakdem bench", "leakdem export", "leakdem sweep", "leakdem figures", "leakdem claims",
           "leakdem report", "leakdem convergence --config", "leakdem anchor ...", "pip ", ".venv/bin/pip", "git clone", "rm ",
           "cffconvert", "python benchmarks/", "leakdem case ...", "leakdem verify", "NUMBA_NUM_THREADS=",
           "python docs/layered_column.py", "leakdem model-reading", "leakdem pfc-circles", "leakdem claims-compare",
           "leakdem study", "python -m leakdem.studies.")


def _blocks(lang, docs=None):
    """The bodies of the ```` ```lang ```` blocks of the documents, in order."""
    return [b for text in (docs or DOCS).values() for b in re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)]


def _runoutput_commands():
    """The ``:command:`` of every ``{runoutput}`` block of the manual."""
    out = []
    for block in _blocks(r"\{runoutput\}[^\n]*"):
        out += [m.group(1).strip() for m in re.finditer(r"^:command:\s*(.+)$", block, flags=re.M)]
    return out


def _doc_of(cmd):
    """The text of the first document that holds ``cmd``."""
    return next(text for text in DOCS.values() if cmd in text)


def _bash_commands():
    out = []
    for block in _blocks("bash"):
        for line in block.splitlines():
            line = re.sub(r"\s+#.*$", "", line).strip()
            if not line or line.startswith("#"):
                continue
            out += [c.strip() for c in line.split(";") if c.strip()]
    return out


def _inline_commands():
    """``(command, expected to fail)`` for every inline code span that is a command."""
    out = []
    for text in DOCS.values():
        text = re.sub(r"```.*?```", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)  # spans only
        for m in re.finditer(r"`([^`\n]+)`", text):
            cmd = m.group(1).strip()
            if cmd.startswith(("snakemake ", "make ", "python -m leakdem", "leakdem ")) or cmd == "snakemake":
                after = text[m.end():m.end() + 40]
                out.append((cmd, bool(re.match(r"\s*fails\b", after))))
    return out


def commands():
    """Every documented command as ``(command, expected to fail)``, in document order, once."""
    seen, out = set(), []
    for cmd, fails in ([(c, False) for c in _bash_commands()] + _inline_commands()
                       + [(c, False) for c in _runoutput_commands()]):
        if (cmd, fails) not in seen:
            seen.add((cmd, fails))
            out.append((cmd, fails))
    return out


def _runnable(cmd):
    return cmd.startswith(RUN_PREFIXES) and not cmd.startswith(NOT_RUN)


def _snakemake_args(cmd):
    words = shlex.split(cmd.replace("FILE", "config/smoke.yaml"))
    if words[0] == "time":
        words = words[1:]
    assert words[0] == "snakemake"
    args, i = [], 1
    while i < len(words):
        w = words[i]
        if w == "--profile":
            i += 2
            continue
        if re.fullmatch(r"-j\d*|-n|--dry-run", w):
            i += 1
            continue
        args.append(w)
        i += 1
    return ("-n", "-j2", *args)


@pytest.fixture(scope="module")
def wf(tmp_path_factory):
    """A workflow copy with my-sweep.yaml made as the README says."""
    d = copy_workflow(tmp_path_factory.mktemp("readme") / "wf")
    cps = [c for c, _ in commands() if c.startswith("cp ")]
    assert cps == ["cp config/config.yaml my-sweep.yaml"], cps
    subprocess.run(shlex.split(cps[0]), cwd=d, check=True)
    change = yaml.safe_load(next(b for b in _blocks("yaml") if b.lstrip().startswith("profile:")))
    text = (d / "my-sweep.yaml").read_text()
    assert "profile: default" in text
    text = text.replace("profile: default", f"profile: {change.pop('profile')}")
    (d / "my-sweep.yaml").write_text(text + "\n" + yaml.safe_dump(change))
    return d


@pytest.fixture(scope="module")
def dry_runs(wf):
    """``{args: CompletedProcess}`` for every documented snakemake command, run at once."""
    todo = {}
    for cmd, _ in commands():
        if _runnable(cmd) and (cmd.startswith("snakemake") or cmd.startswith("time snakemake")):
            todo.setdefault(_snakemake_args(cmd), cmd)
    todo.setdefault(("-n", "-j2", "--configfile", "config/paper.yaml"), "cluster table")

    def run(args):
        return subprocess.run([SNAKEMAKE, *args], cwd=wf, capture_output=True, text=True, timeout=300)
    with ThreadPoolExecutor(max_workers=4) as pool:
        procs = dict(zip(todo, pool.map(run, todo)))
    return procs


def test_every_command_is_run_or_listed_as_not_run():
    cmds = [c for c, _ in commands()]
    assert any(c.startswith("snakemake") for c in cmds)
    unknown = [c for c in cmds if not _runnable(c) and not c.startswith(NOT_RUN)]
    assert not unknown, f"documented commands neither run here nor listed in NOT_RUN: {unknown}"


def test_docstring_lists_the_commands():
    doc = " ".join(__doc__.split())
    missing = [c for c, _ in commands() if _runnable(c) and not c.startswith("cp ") and " ".join(c.split()) not in doc]
    assert not missing, f"add these documented commands to the docstring: {missing}"


def test_snakemake_commands_dry_run(dry_runs):
    failed = {}
    for cmd, fails in commands():
        if not (_runnable(cmd) and "snakemake" in cmd.split()[:2]):
            continue
        proc = dry_runs[_snakemake_args(cmd)]
        out = proc.stdout + proc.stderr
        if fails:
            # The document names the error a misplaced target gives.
            doc = _doc_of(cmd)
            m = re.search(r"`([^`]+)`", doc[doc.index(cmd) + len(cmd) + 1:][:200])
            if proc.returncode == 0 or (m and m.group(1) not in out):
                failed[cmd] = f"documented to fail with {m.group(1) if m else '?'}; rc {proc.returncode}"
        elif proc.returncode != 0:
            failed[cmd] = out[-1500:]
    assert not failed, failed


def test_sweep_profile_plans_its_own_folder(dry_runs):
    proc = dry_runs[_snakemake_args("snakemake -n sweep --configfile my-sweep.yaml")]
    out = proc.stdout
    assert "results/my-sweep/sweep.csv" in out and "results/default/" not in out
    assert re.search(r"^sweep\s+1$", out, flags=re.M)


def _fabricate_case(path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as f:
        f.attrs["kind"] = "leakdem-case"
        f.attrs["leakdem_version"] = "0.1.0"
        f.attrs["seed"] = 1
        f.attrs["config_json"] = json.dumps({"profile": "default"})
        f.attrs["versions"] = json.dumps({"python": sys.version.split()[0]})
        f.attrs["max_settlement"] = 0.5
        s = f.create_group("series")
        for name, units in (("t", "s"), ("max_settlement", "m"), ("peak_szz", "Pa")):
            s.create_dataset(name, data=np.linspace(0.0, 1.0, 5)).attrs["units"] = units
    return path


def _leakdem_commands():
    out = []
    for cmd, _ in commands():
        if not (_runnable(cmd) and cmd.startswith("leakdem")):
            continue
        m = re.fullmatch(r"(.*?)\s*\[(--\w+)\]", cmd)  # an optional flag: with and without
        out += [m.group(1), f"{m.group(1)} {m.group(2)}"] if m else [cmd]
    return out


def test_leakdem_help_and_info(tmp_path):
    cmds = _leakdem_commands()
    assert "leakdem --help" in cmds and any(c.startswith("leakdem info") for c in cmds)
    failed = {}
    for cmd in cmds:
        words = shlex.split(cmd)
        if words[1] == "info":
            _fabricate_case(tmp_path / words[2])
        elif "--help" not in words:
            failed[cmd] = "neither --help nor info: list it in NOT_RUN or run it here"
            continue
        proc = subprocess.run([LEAKDEM, *words[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=120)
        if proc.returncode != 0:
            failed[cmd] = proc.stderr[-800:]
        elif "--json" in words:
            assert json.loads(proc.stdout)["kind"] == "leakdem-case"
        elif words[1] == "info":
            assert "leakdem-case" in proc.stdout and "peak_szz" in proc.stdout
    assert not failed, failed


def test_every_subcommand_help_shows_defaults_and_units():
    """`leakdem --help; leakdem case --help   # every option, with units`: every
    subcommand has a description; those of bench, bed, case and convergence show every
    option's default."""
    from leakdem.cli import build_parser
    ap = build_parser()
    sub = next(a for a in ap._actions if a.dest == "command")
    for name, p in sub.choices.items():
        assert p.description, f"leakdem {name} has no description"
        if name not in ("bench", "bed", "case", "convergence"):
            continue
        text = " ".join(p.format_help().split())
        for a in p._actions:
            if a.option_strings and a.default not in (None, False, [], "==SUPPRESS==") and a.nargs != 0:
                assert f"(default: {a.default})" in text, (name, a.dest)


def test_python_example_reads_a_case_artefact(tmp_path):
    code = next(b for b in _blocks("python") if "h5py.File" in b)  # the artefact-reading example
    path = re.search(r'h5py\.File\("([^"]+)"\)', code).group(1)
    _fabricate_case(tmp_path / path)
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["0.5", "Pa"]


def test_make_targets_exist():
    cmds = [c for c, _ in commands() if _runnable(c) and c.startswith("make ")]
    assert {"make test", "make reproduce"} <= set(cmds)
    for cmd in cmds:
        words = shlex.split(cmd)
        proc = subprocess.run(["make", "-n", *words[1:]], cwd=REPO, capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0, (cmd, proc.stderr)
    out = subprocess.run(["make", "-n", "reproduce", "CORES=8"], cwd=REPO, capture_output=True, text=True).stdout
    assert "snakemake -j8" in out


def test_config_table_is_current():
    """The schema agrees with the package, and the manual's configuration page builds its
    table from the schema (``{config-table}``), so it cannot be stale."""
    assert any(c.startswith("python -m leakdem.docs") for c, _ in commands())
    proc = subprocess.run([sys.executable, "-m", "leakdem.docs", "--check", "--root", str(REPO)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr


def _requests(output):
    """``{rule: (threads, mem_mb, runtime)}`` from a dry run's job blocks (the first of each rule)."""
    out = {}
    for block in re.split(r"\n(?=(?:local)?rule \w+:)", output):
        m = re.match(r"(?:local)?rule (\w+):", block)
        r = re.search(r"resources: .*?runtime=(\d+), mem_mb=(\d+)", block)
        if m and r and m.group(1) not in out:
            t = re.search(r"threads: (\d+)", block)
            out[m.group(1)] = (int(t.group(1)) if t else 1, int(r.group(2)), int(r.group(1)))
    return out


def _declared_threads(rule):
    """The ``threads:`` of the rule's last definition (1 when it declares none)."""
    found = None
    for smk in sorted((REPO / "workflow/rules").glob("*.smk")):
        lines = smk.read_text().splitlines()
        for i, line in enumerate(lines):
            if line.strip() != f"rule {rule}:":
                continue
            indent, found = len(line) - len(line.lstrip()), 1
            for body in lines[i + 1:]:
                if body.strip() and len(body) - len(body.lstrip()) <= indent:
                    break
                m = re.match(r"\s+threads: (\d+)", body)
                if m:
                    found = int(m.group(1))
    assert found is not None, f"no rule {rule} in workflow/rules"
    return found


def test_cluster_table_matches_the_dry_runs(dry_runs):
    default = _requests(dry_runs[("-n", "-j2")].stdout)
    paper = _requests(dry_runs[("-n", "-j2", "--configfile", "config/paper.yaml")].stdout)
    doc = _doc_of("**Per-rule resources.**")
    start = doc.index("**Per-rule resources.**")
    end = re.search(r"\n#{1,2} ", doc[start:])
    section = doc[start:start + end.start()] if end else doc[start:]
    rows = [r for r in section.splitlines() if r.startswith("| `")]
    assert rows
    checked = 0
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        rules = re.findall(r"`(\w+)`", cells[0])
        for rule in rules:
            for col, got in ((cells[2], default), (cells[3], paper)):
                if rule not in got:
                    continue  # not part of that target (the sweep)
                if col == "same":
                    col = cells[2]
                m = re.match(r"(\d+) MB, (\d+) min", col)
                assert m, (rule, col)
                _, mem, minutes = got[rule]
                assert (int(m.group(1)), int(m.group(2))) == (mem, minutes), \
                    f"documented request for {rule} ({col}) != dry run ({mem} MB, {minutes} min)"
                checked += 1
            # A dry run reports one thread for every job; the threads are the rule's own.
            assert int(cells[1]) == _declared_threads(rule), (rule, cells[1])
    assert checked >= 8


def test_no_target_after_configfile_anywhere():
    """`--configfile` takes every following word as a file: a documented command with a
    target after it (README, manual, Snakefile, profiles, config comments) fails. The
    documents' one such command is the documented failure. A second config file is not a
    target."""
    files = [*(REPO / name for name in DOCS), REPO / "Snakefile", *sorted((REPO / "profiles").rglob("*.yaml")),
             *sorted((REPO / "config").glob("*.yaml")), *sorted((REPO / "workflow/rules").glob("*.smk"))]
    bad = []
    for f in files:
        for m in re.finditer(r"snakemake[^`\n#]*?--configfile [^\s`]+ +(?!-)(?![\w/.]*\.ya?ml\b)(\w[\w/.]*)", f.read_text()):
            text = f.read_text()
            if not re.match(r"`?\s*fails\b", text[m.end():m.end() + 10]):
                bad.append(f"{f.name}: {m.group(0)}")
    assert not bad, bad
