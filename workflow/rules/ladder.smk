# The particle-size ladder (`snakemake -j2 ladder`): the ladder's case at every rung of
# ladder.particle_scale, on packings of its own (bed seeds bed.seed + k), each run lasting
# ladder.paper_duration paper seconds, so that it passes its own calibrated horizon. The
# rung at the profile's own scale reuses the profile's artefacts of that case where it has
# them (the same config, only longer). A rung reruns alone, a killed run resumes from its
# checkpoint (results/<profile>/ladder/work/<run>/), and a single run is a file target,
# e.g. `snakemake -j2 results/default/ladder/cases/s2-r0.h5`.
# Not part of the default target: the fine rungs cost hours on two cores (ladder.md).

from leakdem.report.ladder import LadderConfig, plan_ladder

LAD = f"{R}/ladder"
LAD_STUDY = LadderConfig.from_dict(config["ladder"])
try:
    LAD_PLAN = plan_ladder(config, LAD_STUDY)
    LAD_ERROR = ""
except ConfigError as exc:
    LAD_PLAN, LAD_ERROR = {}, str(exc)
for _v in LAD_PLAN.values() if not (LAD_ERROR or DRY_RUN) else ():
    _write_effective_config(f"{LAD}/configs/{_v.name}.yaml", _v.config)


def _ladder_reused(name):
    """The profile's own artefact of this run, where the profile runs the same case at the
    same scale with at least this many packings; else None."""
    v = LAD_PLAN[name]
    case = LAD_STUDY.case
    if not math.isclose(v.value, float(config["particles"]["particle_scale"])) or case not in CASE_KEYS:
        return None
    keys = CASE_KEYS[case]
    return f"{R}/cases/{keys[v.replicate]}.h5" if v.replicate < len(keys) else None


LAD_RUNS = {n: (_ladder_reused(n) or f"{LAD}/cases/{n}.h5") for n in LAD_PLAN}
LAD_OWN = [n for n in LAD_PLAN if _ladder_reused(n) is None]

wildcard_constraints:
    rung="|".join(re.escape(n) for n in LAD_OWN) or "no-run",


def lad_config(wc):
    return f"{LAD}/configs/{wc.rung}.yaml"


def lad_run(wc):
    return RunConfig.from_dict(LAD_PLAN[wc.rung].config)


rule ladder_bed:
    input:
        **CALIBRATION_INPUT,
        **LAYER_CALIBRATION_INPUT,
    output:
        f"{LAD}/beds/{{rung}}.h5",
    params:
        config=lad_config,
        calibration=CALIBRATION_ARG + LAYER_CALIBRATION_ARG,
        settings=lambda wc: LAD_PLAN[wc.rung].settings,
    threads: 1
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=lambda wc, attempt: bed_minutes(lad_run(wc), attempt),
    log:
        f"{LAD}/logs/bed_{{rung}}.log",
    benchmark:
        f"{LAD}/benchmarks/bed_{{rung}}.tsv"
    shell:
        ENV + " leakdem bed --config {params.config} {params.calibration} --out {output} > {log} 2>&1"


rule ladder_case:
    input:
        bed=f"{LAD}/beds/{{rung}}.h5",
        **CALIBRATION_INPUT,
        **LAYER_CALIBRATION_INPUT,
    output:
        f"{LAD}/cases/{{rung}}.h5",
    params:
        config=lad_config,
        calibration=CALIBRATION_ARG + LAYER_CALIBRATION_ARG,
        case=LAD_STUDY.case,
        work=lambda wc: f"{LAD}/work/{wc.rung}",
        settings=lambda wc: LAD_PLAN[wc.rung].settings,
    # One core per run: two runs share the two cores, and the cost is a single-core figure.
    threads: 1
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=lambda wc, threads, attempt: run_minutes(lad_run(wc), threads, attempt),
    log:
        f"{LAD}/logs/case_{{rung}}.log",
    benchmark:
        f"{LAD}/benchmarks/case_{{rung}}.tsv"
    shell:
        ENV + " leakdem case --config {params.config} --bed {input.bed} {params.calibration} --case {params.case}"
        " --threads {threads} --work-dir {params.work} --out {output} > {log} 2>&1"


if LAD_ERROR:

    rule ladder:
        run:
            raise ValueError(f"bad input: {LAD_ERROR}")

else:

    rule ladder:
        input:
            list(LAD_RUNS.values()),
        output:
            csv=f"{LAD}/ladder.csv",
            md=f"{LAD}/ladder.md",
            png=f"{LAD}/ladder.png",
            disc=f"{LAD}/discretisation.csv",
        params:
            config=CFG,
            runs=" ".join(f"--run {n}={p}" for n, p in LAD_RUNS.items()),
            settings=json.dumps(LAD_STUDY.to_dict(), sort_keys=True),
        log:
            f"{LAD}/logs/ladder.log",
        shell:
            "MPLBACKEND=Agg leakdem ladder --config {params.config} {params.runs} --out-dir {LAD}"
            " --benchmark-dir {LAD}/benchmarks > {log} 2>&1"
