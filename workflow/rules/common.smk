# Names, paths and the per-rule settings that act as rerun triggers.
#
# Each rule passes the effective config file (results/<profile>/config.yaml, written
# below) to the CLI, and through `params:` exactly the config values its output depends
# on, as sorted JSON. Snakemake's `params` trigger then reruns a job only when one of
# those values changes; the config file itself is not an input, so editing an unrelated
# key reruns nothing.

import json
import os
import shutil
import sys
from pathlib import Path

import yaml

from leakdem.config import RunConfig
from leakdem.report.cases import KEY_PATTERN, SIGMA_PATTERN, case_key, parse_case_key, sigma_label
from leakdem.report.figures import FIGURES
from leakdem.scenes.shear import ShearConfig

# Second check, by the package itself (cross-key rules: opening narrower than the pipe,
# water table inside the box, ...). Raises a ConfigError naming the key.
RunConfig.from_dict(config)
ShearConfig.from_dict(config["shear"])

PROFILE = config["profile"]
R = f"results/{PROFILE}"
CFG = f"{R}/config.yaml"


def _write_effective_config(path, cfg):
    """The validated config with every default filled in, as the CLI reads it.

    Rewritten only when its content changes, so its timestamp means something."""
    text = "# Effective configuration of this profile, written by the Snakefile; do not edit.\n" \
        + yaml.safe_dump(json.loads(json.dumps(cfg)), sort_keys=False)
    p = Path(path)
    if not p.exists() or p.read_text() != text:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)


_write_effective_config(CFG, config)

wildcard_constraints:
    sigma=SIGMA_PATTERN,
    key=KEY_PATTERN,


class Untracked:
    """A value shown in the shell command but not a rerun trigger.

    Snakemake leaves parameters it cannot represent (not builtins) out of its `params`
    comparison; the case *name* is such a value, since cases with equal settings share
    one artefact and renaming a case changes nothing about the simulation."""

    def __init__(self, value):
        self.value = value

    def __str__(self):
        return str(self.value)


def settings(*sections, drop=()):
    """Sorted JSON of the named config sections, without the keys in ``drop``
    (``"section.key"``): the rerun trigger of a rule."""
    out = {}
    for s in sections:
        v = config[s]
        if isinstance(v, dict):
            v = {k: x for k, x in v.items() if f"{s}.{k}" not in drop}
        out[s] = v
    return json.dumps(out, sort_keys=True)


# Engine threads do not change results (tested in tests/dem), so they trigger nothing.
SCENE = ("geometry", "particles", "contact", "dem", "bed")
SCENE_DROP = ("dem.threads",)

# Shear tests: one per normal stress.
SIGMAS = [sigma_label(s) for s in config["shear"]["normal_stresses"]]
SHEAR_TESTS = [f"{R}/shear/sigma_{s}.h5" for s in SIGMAS]
SHEAR = f"{R}/shear.h5"
BED = f"{R}/bed.h5"

# Cases: one job per distinct key (opening, water level, replicate).
REPLICATES = int(config["leakage"]["replicates"])
CASE_KEYS = {name: [case_key(spec, r) for r in range(REPLICATES)]
             for name, spec in config["cases"].items()}
KEY_CASE = {}
for _name, _keys in CASE_KEYS.items():
    for _k in _keys:
        KEY_CASE.setdefault(_k, _name)
CASE_FILES = [f"{R}/cases/{k}.h5" for k in KEY_CASE]


def case_settings(key):
    """Everything a case's result depends on: the scene, the leakage stage (not the
    number of replicates, which only adds jobs), seepage when there is water, and the
    case's own opening, water level and replicate."""
    case = parse_case_key(key)
    spec = config["cases"][KEY_CASE[key]]
    sections = SCENE + ("leakage",) + (("seepage",) if spec["gwl"] > 0 else ())
    base = json.loads(settings(*sections, drop=SCENE_DROP + ("leakage.replicates",)))
    base["case"] = {"defect_width": spec["defect_width"], "gwl": spec["gwl"],
                    "replicate": case["replicate"]}
    return json.dumps(base, sort_keys=True)


def case_args():
    """``--case NAME=artefact`` for every case and replicate, in the config's order."""
    return " ".join(f"--case {name}={R}/cases/{k}.h5" for name, keys in CASE_KEYS.items() for k in keys)


FIGURE_DIR = f"{R}/figures"
FIGURE_FILES = [f"{FIGURE_DIR}/{name}.png" for name in FIGURES]
CLAIMS = f"{R}/claims.csv"
CLAIMS_MD = f"{R}/claims.md"
REPORT = f"{R}/report.md"

# The shell rules call the `leakdem` on PATH; when there is none (Snakemake started as
# .venv/bin/snakemake without activating the venv), the one installed beside this Python.
if shutil.which("leakdem") is None:
    os.environ["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"

# The CLI's engine threads follow the rule's `threads:`; passive OpenMP waiting keeps
# two jobs on two cores from slowing each other (TOOLCHAIN-NOTES).
ENV = "NUMBA_NUM_THREADS={threads} OMP_NUM_THREADS={threads} OMP_WAIT_POLICY=passive"
