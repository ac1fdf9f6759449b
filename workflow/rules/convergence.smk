# The speed/accuracy study (`snakemake -j2 convergence`): the baseline case rerun with
# one knob at a time changed (particle scale, timestep, coupling interval, fluid mesh,
# stress cell), plus replicates of the baseline as the noise floor. Every run has its own
# effective config under results/<profile>/convergence/configs/; runs at another particle
# scale generate their own bed, the others start from the profile's.
# Not part of the default target: it costs about as much as the default reproduction
# (49 min on two cores of an AMD EPYC, 2026-12-24, its runs cut at
# convergence.duration_fraction).

import re

from leakdem.studies.convergence import ConvergenceConfig, plan_variants

from leakdem.errors import ConfigError

CONV = f"{R}/convergence"
CONV_STUDY = ConvergenceConfig.from_dict(config["convergence"])
# A profile whose cases cannot host the study still runs every other target; asking
# for this one then fails with the reason.
try:
    CONV_PLAN = plan_variants(config, CONV_STUDY)
    CONV_ERROR = ""
except ConfigError as exc:
    CONV_PLAN, CONV_ERROR = {"base": None}, str(exc)
# A dry run plans only: it writes no config (the jobs that read them do not run).
for _v in CONV_PLAN.values() if not (CONV_ERROR or DRY_RUN) else ():
    _write_effective_config(f"{CONV}/configs/{_v.name}.yaml", _v.config)

wildcard_constraints:
    variant="|".join(re.escape(n) for n in CONV_PLAN),


def conv_config(wc):
    return f"{CONV}/configs/{wc.variant}.yaml"


def conv_run(wc):
    return RunConfig.from_dict(CONV_PLAN[wc.variant].config)


def conv_bed(wc):
    return f"{CONV}/beds/{wc.variant}.h5" if CONV_PLAN[wc.variant].own_bed else BED


rule convergence_bed:
    input:
        **CALIBRATION_INPUT,
        **LAYER_CALIBRATION_INPUT,
    output:
        f"{CONV}/beds/{{variant}}.h5",
    params:
        config=conv_config,
        calibration=CALIBRATION_ARG + LAYER_CALIBRATION_ARG,
        settings=lambda wc: CONV_PLAN[wc.variant].settings,
    threads: 1
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=lambda wc, attempt: bed_minutes(conv_run(wc), attempt),
    log:
        f"{CONV}/logs/bed_{{variant}}.log",
    benchmark:
        f"{CONV}/benchmarks/bed_{{variant}}.tsv"
    shell:
        ENV + " leakdem bed --config {params.config} {params.calibration} --out {output} > {log} 2>&1"


rule convergence_case:
    input:
        bed=conv_bed,
        **CALIBRATION_INPUT,
        **LAYER_CALIBRATION_INPUT,
    output:
        f"{CONV}/cases/{{variant}}.h5",
    params:
        config=conv_config,
        calibration=CALIBRATION_ARG + LAYER_CALIBRATION_ARG,
        case=CONV_STUDY.case,
        replicate=lambda wc: (f"--replicate {CONV_PLAN[wc.variant].replicate}"
                              if CONV_PLAN[wc.variant].replicate else ""),
        work=lambda wc: f"{CONV}/work/{wc.variant}",
        settings=lambda wc: CONV_PLAN[wc.variant].settings,
    # One core per run: the cost figures are single-core wall times.
    threads: 1
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=lambda wc, threads, attempt: run_minutes(conv_run(wc), threads, attempt),
    log:
        f"{CONV}/logs/case_{{variant}}.log",
    benchmark:
        f"{CONV}/benchmarks/case_{{variant}}.tsv"
    shell:
        ENV + " leakdem case --config {params.config} --bed {input.bed} {params.calibration} --case {params.case}"
        " {params.replicate} --threads {threads} --work-dir {params.work} --out {output} > {log} 2>&1"


if CONV_ERROR:

    rule convergence:
        run:
            raise ValueError(f"bad input: {CONV_ERROR}")

else:

    rule convergence:
        input:
            [f"{CONV}/cases/{n}.h5" for n in CONV_PLAN],
        output:
            csv=f"{CONV}/convergence.csv",
            md=f"{CONV}/convergence.md",
            png=f"{CONV}/convergence.png",
        params:
            config=CFG,
            runs=" ".join(f"--run {n}={CONV}/cases/{n}.h5" for n in CONV_PLAN),
            settings=json.dumps(CONV_STUDY.to_dict(), sort_keys=True),
        log:
            f"{CONV}/logs/convergence.log",
        shell:
            "leakdem convergence --config {params.config} {params.runs} --out-dir {CONV}"
            " --benchmark-dir {CONV}/benchmarks > {log} 2>&1"
