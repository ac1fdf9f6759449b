"""FiPy never sees leakdem's arguments.

FiPy reads ``sys.argv`` while it is imported (an optparse parser for ``--cache`` that is
given every argument containing that text, and switches such as ``--inline``), so
``leakdem bench ... --cache-dir DIR`` died with ``no such option: --cache-dir`` as soon
as a seepage case imported FiPy. ``leakdem.seepage._fipy_env`` makes every FiPy module
run under an argument list of its own.

Parse level: in a fresh process, for every subcommand of ``leakdem`` with every option it
documents (and the arguments FiPy reacts to), FiPy is imported through the seepage
solver's own path; a real short ``leakdem bench --leakage ... --cache-dir`` then runs a
seepage case end to end.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from leakdem.cli import build_parser

BIN = Path(sys.executable).parent


def _value(action) -> list[str]:
    if action.nargs == 0:
        return []
    if action.choices:
        return [str(list(action.choices)[0])]
    if action.type is int:
        return ["1"]
    if action.type is float:
        return ["1.0"]
    return ["x.h5"]


def every_option_argv() -> dict[str, list[str]]:
    """``{subcommand: ["leakdem", subcommand, every option with a value]}``."""
    ap = build_parser()
    sub = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    out = {}
    for name, parser in sub.choices.items():
        argv = ["leakdem", "-v", name]
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            if action.option_strings:
                argv += [max(action.option_strings, key=len), *_value(action)]
            else:
                argv += _value(action)
        out[name] = argv
    return out


# Every FiPy module is imported afresh under each argument list, through the seepage
# solver's path (seepage.darcy), then the solver modules the solver uses.
PROBE = r"""
import json, sys
results = {}
for name, argv in json.loads(sys.stdin.read()).items():
    for m in [m for m in sys.modules if m == "fipy" or m.startswith("fipy.")]:
        del sys.modules[m]
    sys.argv = argv
    try:
        from leakdem.seepage import darcy
        darcy._circumcentre_mesh_class()
        import fipy.solvers.scipy, fipy.variables.distanceVariable
        from fipy.solvers.pyAMG.preconditioners import SmoothedAggregationPreconditioner
        results[name] = "ok" if sys.argv == argv else f"sys.argv changed to {sys.argv}"
    except BaseException as exc:
        results[name] = f"{type(exc).__name__}: {exc}"
print(json.dumps(results))
"""


def test_fipy_imports_under_every_subcommands_options():
    argvs = every_option_argv()
    assert {"bench", "case", "verify", "bed", "shear", "calibrate"} <= set(argvs)
    assert "--cache-dir" in argvs["bench"] and "--leakage" in argvs["bench"]
    # What FiPy itself reacts to, and pytest's own cache option.
    argvs["fipy-switches"] = ["leakdem", "--cache", "--no-cache", "--inline", "--petsc", "--trilinos",
                              "--pyamgx", "--lsmlib", "--skfmm", "--cache-clear"]
    proc = subprocess.run([sys.executable, "-c", PROBE], input=json.dumps(argvs), capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = json.loads(proc.stdout.strip().splitlines()[-1])
    assert results == {name: "ok" for name in argvs}, {k: v for k, v in results.items() if v != "ok"}


def test_the_documented_argvs_parse():
    ap = build_parser()
    args = ap.parse_args(["bench", "--scale", "3", "--threads", "1", "--leakage", "1.0", "--cache-dir", "d"])
    assert (args.scale, args.threads, args.leakage, args.cache_dir) == ([3.0], [1], 1.0, "d")


def test_bench_leakage_with_a_cache_dir_runs(tmp_path):
    """The command of the issue at a coarse scale (about 3,600 disks, 0.005 s of case 2
    with seepage): FiPy is imported and solves; the bench prints its record. The bench's cached bed is made here first, settled only roughly (a few
    thousand steps instead of equilibrium: the bench times whatever bed it is given)."""
    from leakdem.config import SceneConfig
    from leakdem.scenes.bed import generate_bed, write_bed
    scale = 6.5  # the largest whose 0.15 m x scale opening fits the 1 m pipe
    cfg = SceneConfig.from_dict({"particles": {"particle_scale": scale}, "bed": {
        "seed": 1, "expansion_steps": 500, "max_steps": 1000, "ratio_tolerance": 1.0,
        "porosity_tolerance": 0.099, "max_mean_overlap": 1.0}})
    sim, report = generate_bed(cfg)
    cache = tmp_path / "bench"
    write_bed(cache / f"bench_bed_scale{scale:g}_seed1.h5", sim, cfg, report)
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    proc = subprocess.run([str(BIN / "leakdem"), "-q", "bench", "--scale", f"{scale:g}", "--threads", "1",
                           "--leakage", "0.005", "--cache-dir", str(cache)], capture_output=True, text=True,
                          env=env, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "no such option" not in proc.stderr
    records = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    assert [r["name"] for r in records] == ["leakage"]
    assert records[0]["steps"] > 0 and records[0]["particle_steps_per_s"] > 0
    assert (cache / "leakage" / f"leak_scale{scale:g}.h5").exists()


if __name__ == "__main__":  # pragma: no cover
    pytest.main([__file__])
