# The studies beside the reproduction, as targets (leakdem.studies, one module each): each
# names the artefacts it reads as its inputs, so it reruns when one of them changes, and only
# it. `snakemake -j2 shoulder_height`, `pfc_circles`, `inflow_mesh` (after `convergence`),
# `default_run`, `verify`, `model_reading` (after the variants' own targets). Not part of the
# default target. The registry (leakdem.studies.STUDIES) lists them with their run outputs.

# The baseline's packings: the cases of the baseline (case 2) on every bed seed.
STUDY_BASELINE = [f"{R}/cases/{k}.h5" for k in CASE_KEYS.get("2", [])]


rule shoulder_height:
    input:
        STUDY_BASELINE,
    output:
        f"{R}/shoulder_height.md",
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=20,
    log:
        f"{R}/logs/shoulder_height.log",
    shell:
        "MPLBACKEND=Agg python -m leakdem.studies.shoulder_height {input} --out {output} > {log} 2>&1"


rule pfc_circles:
    input:
        CASE_FILES,
    output:
        f"{R}/pfc_circles.md",
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=20,
    log:
        f"{R}/logs/pfc_circles.log",
    shell:
        "leakdem pfc-circles --folder {R} --out {output} > {log} 2>&1"


rule inflow_mesh:
    input:
        base=STUDY_BASELINE[:1],
        variants=[f"{R}/convergence/cases/mesh_factor-0.5.h5", f"{R}/convergence/cases/mesh_factor-0.25.h5"],
    output:
        f"{R}/inflow_mesh.md",
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=60,
    log:
        f"{R}/logs/inflow_mesh.log",
    shell:
        "python -m leakdem.studies.inflow_mesh --config {CFG} --case {input.base} {input.variants} --times 0 3 end"
        " --out {output} > {log} 2>&1"


# The default run's record: its jobs' wall, CPU and memory (Snakemake's benchmark files), the
# baseline's noise floor; the wall time of the whole run where `make reproduce` wrote it.
rule default_run:
    input:
        CLAIMS,
        STUDY_BASELINE,
    output:
        f"{R}/default_run.md",
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=10,
    log:
        f"{R}/logs/default_run.log",
    shell:
        "python -m leakdem.studies.default_run --results {R} --out {output} > {log} 2>&1"


# The verification gallery: no profile's artefacts, the same for every profile.
rule verify:
    output:
        "results/verify/verify.md",
        "results/verify/verify.csv",
    threads: 2
    resources:
        mem_mb=2000,
        runtime=30,
    log:
        "results/verify/verify.log",
    shell:
        "NUMBA_NUM_THREADS={threads} leakdem verify --out results/verify > {log} 2>&1"


# The model read two ways (where the pipe sits, what drives the water): the default beside
# the variants' profiles, each made by its own target (config/studies/<name>.yaml) and, for
# the Ergun reading, one case on the default's first bed. A variant not made yet is a
# missing input, named with the command that makes it.
MODEL_READING_VARIANTS = {
    "axis, onset flux (default)": R,
    "axis, fixed head": "results/axis_head",
    "crown, fixed head": "results/crown_head",
    "axis, onset flux, Ergun (1 packing)": "results/ergun",
}


def other_profile_cases(folder):
    """The case artefacts of another profile's finished folder; where it has none, its
    config.yaml, a missing input that Snakemake names with the folder."""
    import glob
    return sorted(glob.glob(f"{folder}/cases/*.h5")) or [f"{folder}/config.yaml"]


def model_reading_cases(wildcards):
    return CASE_FILES + [p for folder in MODEL_READING_VARIANTS.values() if folder != R
                         for p in other_profile_cases(folder)]


rule model_reading:
    input:
        model_reading_cases,
    output:
        "results/model_reading.md",
        "results/model_reading.csv",
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=20,
    params:
        variants=" ".join(f"--variant '{label}={folder}'" for label, folder in MODEL_READING_VARIANTS.items()),
    log:
        "results/logs/model_reading.log",
    shell:
        "leakdem model-reading {params.variants} --out {output[0]} > {log} 2>&1"


# The jamming width of a dry bed (W/d below which arches stop the erosion): its own fixed
# scene (a 1.6 m x 0.8 m box at scale 2), no profile's artefact, the same for every profile.
rule jamming_width:
    output:
        "results/jamming/jamming.csv",
        "results/jamming/jamming_runs.csv",
        "results/jamming/jamming_series.csv",
    threads: 1
    resources:
        mem_mb=SMALL_MEM_MB,
        runtime=20,
    log:
        "results/jamming/jamming_width.log",
    shell:
        ENV + " python -m leakdem.studies.jamming_width --out results/jamming > {log} 2>&1"


# The probability that the crown opening jams, over bed seeds: the profile's scene at scale 3
# with its own (calibrated) material and with Table 2's as published, the paper's three
# openings, dry and at GWL 4 m, five beds each. Its beds and meshes are outputs, so a new
# calibration rebuilds them.
rule crown_jam:
    input:
        calibration=CALIBRATION,
    output:
        md=f"{R}/jamming/crown/jam.md",
        csv=f"{R}/jamming/crown/jam.csv",
        series=f"{R}/jamming/crown/jam_series.csv",
        beds=directory(f"{R}/jamming/crown/beds"),
        work=directory(f"{R}/jamming/crown/work"),
    threads: 1
    resources:
        mem_mb=1500,
        runtime=60,
    log:
        f"{R}/logs/crown_jam.log",
    shell:
        ENV + " python -m leakdem.studies.crown_jam --profile {CFG} --calibration {input.calibration}"
        " --scales 3 --materials table2 calibrated --window 0.5 --out {R}/jamming/crown > {log} 2>&1"


# Which modelling choice the paper leaves open moves the crown opening's jamming: the
# middle opening with the calibrated material on the same five beds, dry and at GWL 4 m,
# each choice changed alone against the reference (sharp edges, the disks' own contact law
# on the pipe, the bed as generated): frictionless disk-pipe contacts, a 0.1 m pipe wall
# with radial faces, the stress locked in by the compaction released (radii x0.999) or
# added (x1.002).
rule crown_jam_choices:
    input:
        calibration=CALIBRATION,
    output:
        md=f"{R}/jamming/choices/jam.md",
        csv=f"{R}/jamming/choices/jam.csv",
        series=f"{R}/jamming/choices/jam_series.csv",
        beds=directory(f"{R}/jamming/choices/beds"),
        work=directory(f"{R}/jamming/choices/work"),
    threads: 1
    resources:
        mem_mb=1500,
        runtime=90,
    log:
        f"{R}/logs/crown_jam_choices.log",
    shell:
        ENV + " python -m leakdem.studies.crown_jam --profile {CFG} --calibration {input.calibration}"
        " --scales 3 --materials calibrated --widths 0.15 --window 0.5 --pipe same mu=0,mu_r=0"
        " --wall 0 0.1 --locked-in 1 0.999 1.002 --out {R}/jamming/choices > {log} 2>&1"


# SIGTERM to exit on the profile's case with water: the grace period a batch system must
# give (docs/manual/robustness.md). One engine thread; two stops, from scratch each.
rule grace_period:
    input:
        bed=bed_of(0),
        **CALIBRATION_INPUT,
    output:
        f"{R}/grace_period.md",
    threads: 1
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=15,
    params:
        calibration=f"--calibration {CALIBRATION}" if CALIBRATED else "",
        case=("1" if "1" in config["cases"] else sorted(config["cases"])[0]),
    log:
        f"{R}/logs/grace_period.log",
    shell:
        "python -m leakdem.studies.grace_period --config {CFG} --bed {input.bed} {params.calibration}"
        " --case {params.case} --out {output} > {log} 2>&1"


# The seepage inlet (leakdem.studies.inlet): the baseline's first packing under the other
# inlets at the water table, beside the profile's own. Its reruns are outputs, so a new
# baseline, bed or calibration reruns them.
rule inlet:
    input:
        bed=BED,
        base=STUDY_BASELINE[:1],
        **CALIBRATION_INPUT,
    output:
        md=f"{R}/inlet/inlet_study.md",
        csv=f"{R}/inlet/inlet_study.csv",
        cases=directory(f"{R}/inlet/cases"),
    threads: 2
    resources:
        mem_mb=2 * ARTEFACT_MEM_MB,
        runtime=lambda wildcards, attempt: 2 * run_minutes(RUN, 1, attempt),
    log:
        f"{R}/logs/inlet.log",
    shell:
        "python -m leakdem.studies.inlet --results {R} --factors 1 2 5 --jobs {threads} > {log} 2>&1"


# The fluid mesh per porosity method (centre, kernel) on a bed of its own at scale 5: the
# profile's settings and calibration, no other artefact of it.
rule mesh_convergence:
    input:
        **CALIBRATION_INPUT,
    output:
        f"{R}/mesh_convergence/mesh_convergence.md",
        f"{R}/mesh_convergence/table.json",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=120,
    params:
        calibration=f"--calibration {CALIBRATION}" if CALIBRATED else "",
    log:
        f"{R}/logs/mesh_convergence.log",
    shell:
        "python -m leakdem.studies.mesh_convergence --profile {CFG} {params.calibration}"
        " --out-dir {R}/mesh_convergence > {log} 2>&1"


# The layered example against its uniform counterpart (config/examples/two_layer.yaml and
# two_layer_uniform.yaml, each made by its own target): two profiles' folders.
LAYERED_FOLDERS = ["results/two_layer", "results/two_layer_uniform"]


def layered_inputs(wildcards):
    return [p for folder in LAYERED_FOLDERS for p in [f"{folder}/bed.h5", *other_profile_cases(folder)]]


rule layered:
    input:
        layered_inputs,
    output:
        "results/layered.md",
    threads: 1
    resources:
        mem_mb=SMALL_MEM_MB,
        runtime=5,
    params:
        folders=" ".join(LAYERED_FOLDERS),
    log:
        "results/logs/layered.log",
    shell:
        "python -m leakdem.studies.layered {params.folders} --at 2.1 --out {output} > {log} 2>&1"
