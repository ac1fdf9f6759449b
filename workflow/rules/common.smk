# Names, paths and the per-rule settings that act as rerun triggers.
#
# Each rule passes the effective config file (results/<profile>/config.yaml, written
# below) to the CLI, and through `params:` exactly the config values its output depends
# on, as sorted JSON. Snakemake's `params` trigger then reruns a job only when one of
# those values changes; the config file itself is not an input, so editing an unrelated
# key reruns nothing.

import json
import math
import os
import shutil
import sys
from pathlib import Path

import yaml

from leakdem.config import PAPER_TIMESTEP_SAFETY, RunConfig, load_profile, paper_timestep
from leakdem.naming import KEY_PATTERN, SIGMA_PATTERN, case_key, parse_case_key, sigma_label
from leakdem.report.figures import FIGURES

# Second check, by the package's one profile loader (the CLI's too): every section and
# the cross-key rules (opening narrower than the pipe, water table inside the box, ...),
# and every case's parameters, seepage model included, so a bad value fails here, before
# any job is planned. Raises a ConfigError naming the key, the value and what is allowed.
_, RUN = load_profile(config)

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


# Refuse settings that differ from the artefacts already in the folder, unless asked to
# replace them; a dry run plans only, so it records nothing.
from leakdem.profiles import OVERWRITE_KEY, check_results_folder, is_dry_run
check_results_folder(config, R)
DRY_RUN = workflow.dryrun or is_dry_run(sys.argv)
if not DRY_RUN:
    _write_effective_config(CFG, {k: v for k, v in config.items() if k != OVERWRITE_KEY})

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


def bed_of(replicate):
    """The bed of realisation ``replicate``: the profile's bed, or beds/bed_r<k>.h5."""
    return BED if int(replicate) == 0 else f"{R}/beds/bed_r{int(replicate)}.h5"
# The direct-shear calibration of the contact micro-parameters. With contact.source
# calibrated (the default) it is an input of the bed, of every case and of the claims
# and report, so a new calibration target reruns calibrate -> bed -> cases -> tables;
# the shear tests stay Table 2's (they give "Table 2's own angle"). With table2 nothing
# downstream depends on it.
CALIBRATION = f"{R}/calibration.h5"
CALIBRATED = RUN.scene.contact.source == "calibrated"
CALIBRATION_INPUT = {"calibration": CALIBRATION} if CALIBRATED else {}
CALIBRATION_ARG = f"--calibration {CALIBRATION}" if CALIBRATED else ""
# A ground layer with its own contact whose source is calibrated gets its own calibration
# (rule calibrate_layer, on its own grains), an input of the bed and every case.
from leakdem.scenes.calibration import calibrated_layers
LAYER_CALIBRATIONS = [f"{R}/calibration_layer{k}.h5" for k in calibrated_layers(RUN.scene)]
LAYER_CALIBRATION_INPUT = {"layer_calibrations": LAYER_CALIBRATIONS} if LAYER_CALIBRATIONS else {}
# Appended to CALIBRATION_ARG by the bed and case rules (empty for a uniform ground, so
# their params and commands are as before).
LAYER_CALIBRATION_ARG = "".join(f" --layer-calibration {p}" for p in LAYER_CALIBRATIONS)

# Cases: one job per distinct key (opening, water level, replicate).
# Realisation r > 0 of a case runs on its own bed (seed bed.seed + r): replicates sample
# the packing, not only the flow.
CASE_KEYS = {name: [case_key(spec, r) for r in range(RUN.replicates_of(name))]
             for name, spec in config["cases"].items()}
# The sweep's cases (sweep_W<w>_gwl<g>, sweep.replicates each) join the same table, so a
# sweep point equal to an explicit case shares its artefact and job. Figures, claims and
# the report keep to the explicit cases: a sweep would reshape their W and GWL series.
SWEEP_KEYS = {name: [case_key(spec, r) for r in range(RUN.replicates_of(name))]
              for name, spec in RUN.sweep_cases().items()}
CASE_SPECS = {**config["cases"],
              **{name: {"defect_width": s.defect_width, "gwl": s.gwl, "defect_angle": s.defect_angle}
                 for name, s in RUN.sweep_cases().items()}}
KEY_CASE = {}
for _name, _keys in (*CASE_KEYS.items(), *SWEEP_KEYS.items()):
    for _k in _keys:
        KEY_CASE.setdefault(_k, _name)
CASE_FILES = list(dict.fromkeys(f"{R}/cases/{k}.h5" for keys in CASE_KEYS.values() for k in keys))
SWEEP_FILES = list(dict.fromkeys(f"{R}/cases/{k}.h5" for keys in SWEEP_KEYS.values() for k in keys))


def case_settings(key):
    """Everything a case's result depends on: the scene, the leakage stage (not the
    number of replicates, which only adds jobs), seepage when there is water, and the
    case's own opening, water level and replicate."""
    case = parse_case_key(key)
    spec = CASE_SPECS[KEY_CASE[key]]
    # Recharge feeds water at the surface whatever the water table.
    wet = spec["gwl"] > 0 or config["seepage"]["top_boundary"] == "recharge"
    sections = SCENE + ("leakage",) + (("seepage",) if wet else ())
    # The first realisation runs the whole leakage whatever replicate_duration says.
    drop = ("leakage.replicates",) + (("leakage.replicate_duration",) if case["replicate"] == 0 else ())
    base = json.loads(settings(*sections, drop=SCENE_DROP + drop))
    base["case"] = {"defect_width": spec["defect_width"], "gwl": spec["gwl"],
                    "replicate": case["replicate"], "bed_seed": RUN.bed_seed(case["replicate"])}
    spec_ = RUN.cases[KEY_CASE[key]]
    if not spec_.crown_only:  # a crown case's trigger is what it always was
        base["case"]["defects"] = [list(d) for d in spec_.defects()]
    return json.dumps(base, sort_keys=True)


def case_args():
    """``--case NAME=artefact`` for every case and replicate, in the config's order."""
    return " ".join(f"--case {name}={R}/cases/{k}.h5" for name, keys in CASE_KEYS.items() for k in keys)


FIGURE_DIR = f"{R}/figures"
FIGURE_FILES = [f"{FIGURE_DIR}/{name}.png" for name in FIGURES]
CLAIMS = f"{R}/claims.csv"
CLAIMS_MD = f"{R}/claims.md"
CLAIMS_PLOT = f"{R}/claims_vs_horizon.png"
REPORT = f"{R}/report.md"

# The shell rules call the `leakdem` on PATH; when there is none (Snakemake started as
# .venv/bin/snakemake without activating the venv), the one installed beside this Python.
if shutil.which("leakdem") is None:
    os.environ["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"

# The CLI's engine threads follow the rule's `threads:`; passive OpenMP waiting keeps
# two jobs on two cores from slowing each other (TOOLCHAIN-NOTES).
ENV = "NUMBA_NUM_THREADS={threads} OMP_NUM_THREADS={threads} OMP_WAIT_POLICY=passive"


# Cluster resources (mem_mb; runtime in minutes), from the profile's size so a paper-scale
# run asks for more. Local runs ignore them unless given --resources. Calibrated on the
# default profile (particle_scale 3: 16,300 disks, 233,632 steps; a case 6-9.5 min and
# 230-255 MB, the bed 30 s and 190 MB) and on particle_scale 1 (146,000 disks; a case
# ~1 GB, the bed 10 min). A retry (--retries) gets `attempt` times the runtime.
def _n_particles(run):
    """Disks in the box: solid area over the mean disk area."""
    g, p = run.scene.geometry, run.scene.particles
    a, b = p.radius_range
    area = (g.width * g.height - math.pi * g.pipe_radius ** 2) * (1.0 - run.scene.bed.porosity)
    return area / (math.pi * (a * a + a * b + b * b) / 3.0)


def _case_steps(run):
    """A case's DEM steps: the step is ~timestep_safety / 0.8 x the paper-style step x
    particle_scale (measured 5.15e-5 s at scale 3 and safety 0.8 against 3 x 2.08e-5 s)."""
    sc = run.scene
    step = sc.dem.timestep_safety / PAPER_TIMESTEP_SAFETY * paper_timestep(sc) * sc.particles.particle_scale
    return run.duration() / step


N_PARTICLES = _n_particles(RUN)
CASE_STEPS = _case_steps(RUN)
# Particle-steps per second on one core: the slowest we measured (6.7 M/s, with another
# job beside it; 10-12 M/s alone), so a request is ~2x the expected time (paper scale:
# ~24 h asked, ~14 h expected on one thread).
CORE_RATE = 6.5e6


def _mem_mb(base_mb=250.0, per_particle_kb=5.5, floor=1000):
    """Peak memory of a job that holds the whole bed, x 1.5, in steps of 100 MB."""
    est = base_mb + per_particle_kb * N_PARTICLES / 1000.0
    return max(floor, int(math.ceil(1.5 * est / 100.0)) * 100)


def run_minutes(run, threads, attempt):
    """Runtime request of a case of ``run``. Two threads run at ~1.9x one (README: DEM
    throughput); seepage, start-up and output add a fixed 10 minutes."""
    rate = CORE_RATE * (1.0 + 0.9 * (threads - 1))
    return attempt * int(math.ceil(10 + _n_particles(run) * _case_steps(run) / rate / 60.0))


def bed_minutes(run, attempt):
    """Measured 30 s at 17,000 disks and 622 s at 146,000: ~N^1.5; x3 and 10 minutes spare
    (the bed's steps scale with 0.8 / timestep_safety too)."""
    est_s = 30.0 * (_n_particles(run) / 17000.0) ** 1.5 * 0.8 / run.scene.dem.timestep_safety
    return attempt * int(math.ceil(10 + 3.0 * est_s / 60.0))


def case_runtime(wildcards, threads, attempt):
    return run_minutes(RUN, threads, attempt)


def bed_runtime(wildcards, attempt):
    return bed_minutes(RUN, attempt)


def report_runtime(wildcards, attempt):
    # Figures, claims and the report read snapshots of every disk: 6 s at scale 3.
    return attempt * int(math.ceil(10 + 20.0 * N_PARTICLES / 146000.0))


ARTEFACT_MEM_MB = _mem_mb()
# Shear tests and the fit are small and fixed-size (the shear box is in mean diameters).
SMALL_MEM_MB = 1000


def calibration_minutes(attempt):
    """A calibration trial shears every normal stress (10-40 s each measured, fixed-size
    box): ask 1 minute per test of every allowed trial, plus 10 minutes."""
    n_tests = RUN.calibration.max_trials * len(config["shear"]["normal_stresses"])
    return attempt * int(math.ceil(10 + n_tests))
