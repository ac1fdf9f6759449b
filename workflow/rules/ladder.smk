# The particle-size ladder (`snakemake -j2 ladder`): the ladder's case at every rung of
# ladder.particle_scale, on packings of its own (bed seeds bed.seed + k), each run lasting
# ladder.paper_duration paper seconds, so that it passes its own calibrated horizon. The
# rung at the profile's own scale reuses the profile's artefacts of that case where it has
# them (the same config, only longer). A rung reruns alone, a killed run resumes from its
# checkpoint (results/<profile>/ladder/work/<run>/), and a single run is a file target,
# e.g. `snakemake -j2 results/default/ladder/cases/s2-r0.h5`.
# Not part of the default target: the fine rungs cost hours on two cores (ladder.md).

from leakdem.studies.ladder import LadderConfig, plan_anchor, plan_change_ladder, plan_ladder

LAD = f"{R}/ladder"
LAD_STUDY = LadderConfig.from_dict(config["ladder"])
try:
    LAD_PLAN = plan_ladder(config, LAD_STUDY)
    ANCHOR_PLAN = plan_anchor(config, LAD_STUDY)
    CHANGE_PLAN = plan_change_ladder(config, LAD_STUDY)
    LAD_ERROR = ""
except ConfigError as exc:
    LAD_PLAN, ANCHOR_PLAN, CHANGE_PLAN, LAD_ERROR = {}, {}, {}, str(exc)
# Every run the ladder's bed and case rules make: the rungs, the anchor and the change
# ladder's other cases (each on the bed of the rung's run on the same packing).
LAD_ALL = {**LAD_PLAN, **ANCHOR_PLAN, **{n: v for n, (v, _, _) in CHANGE_PLAN.items()}}
LAD_CASE = {**{n: LAD_STUDY.case for n in {**LAD_PLAN, **ANCHOR_PLAN}}, **{n: c for n, (_, c, _) in CHANGE_PLAN.items()}}
LAD_BED = {**{n: n for n in {**LAD_PLAN, **ANCHOR_PLAN}}, **{n: b for n, (_, _, b) in CHANGE_PLAN.items()}}
for _v in LAD_ALL.values() if not (LAD_ERROR or DRY_RUN) else ():
    _write_effective_config(f"{LAD}/configs/{_v.name}.yaml", _v.config)


def _ladder_reused(name):
    """The profile's own artefact of this run, where the profile runs the same case at the
    same scale with at least this many packings; else None."""
    v = LAD_ALL[name]
    case = LAD_CASE[name]
    if not math.isclose(v.value, float(config["particles"]["particle_scale"])) or case not in CASE_KEYS:
        return None
    keys = CASE_KEYS[case]
    return f"{R}/cases/{keys[v.replicate]}.h5" if v.replicate < len(keys) else None


LAD_RUNS = {n: (_ladder_reused(n) or f"{LAD}/cases/{n}.h5") for n in LAD_PLAN}
LAD_OWN = [n for n in LAD_ALL if _ladder_reused(n) is None]
# The change ladder reads the ladder's runs of its rungs beside its own.
CHANGE_SCALES = [float(s) for s in LAD_STUDY.change_particle_scale]
CHANGE_RUNS = {**{n: p for n, p in LAD_RUNS.items() if any(math.isclose(LAD_ALL[n].value, s) for s in CHANGE_SCALES)},
               **{n: (_ladder_reused(n) or f"{LAD}/cases/{n}.h5") for n in CHANGE_PLAN}}

wildcard_constraints:
    rung="|".join(re.escape(n) for n in LAD_OWN) or "no-run",


def lad_config(wc):
    return f"{LAD}/configs/{wc.rung}.yaml"


def lad_run(wc):
    return RunConfig.from_dict(LAD_ALL[wc.rung].config)


rule ladder_bed:
    input:
        **CALIBRATION_INPUT,
        **LAYER_CALIBRATION_INPUT,
    output:
        f"{LAD}/beds/{{rung}}.h5",
    params:
        config=lad_config,
        calibration=CALIBRATION_ARG + LAYER_CALIBRATION_ARG,
        settings=lambda wc: LAD_ALL[wc.rung].settings,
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
        bed=lambda wc: f"{LAD}/beds/{LAD_BED[wc.rung]}.h5",
        **CALIBRATION_INPUT,
        **LAYER_CALIBRATION_INPUT,
    output:
        f"{LAD}/cases/{{rung}}.h5",
    params:
        config=lad_config,
        calibration=CALIBRATION_ARG + LAYER_CALIBRATION_ARG,
        case=lambda wc: LAD_CASE[wc.rung],
        work=lambda wc: f"{LAD}/work/{wc.rung}",
        settings=lambda wc: LAD_ALL[wc.rung].settings,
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
        " --threads {threads} --work-dir {params.work} --auto-resume --out {output} > {log} 2>&1"


if LAD_ERROR:

    rule ladder:
        run:
            raise ValueError(f"bad input: {LAD_ERROR}")

    rule anchor:
        run:
            raise ValueError(f"bad input: {LAD_ERROR}")

    rule change_ladder:
        run:
            raise ValueError(f"bad input: {LAD_ERROR}")

else:

    rule ladder:
        input:
            runs=list(LAD_RUNS.values()),
            **CALIBRATION_INPUT,
        output:
            csv=f"{LAD}/ladder.csv",
            md=f"{LAD}/ladder.md",
            png=f"{LAD}/ladder.png",
            disc=f"{LAD}/discretisation.csv",
            claims=f"{LAD}/ladder_claims.md",
        params:
            config=CFG,
            runs=" ".join(f"--run {n}={p}" for n, p in LAD_RUNS.items()),
            settings=json.dumps({k: v for k, v in LAD_STUDY.to_dict().items() if not k.startswith("anchor_")},
                                sort_keys=True),
        log:
            f"{LAD}/logs/ladder.log",
        shell:
            "MPLBACKEND=Agg leakdem ladder --config {params.config} {params.runs} --out-dir {LAD}"
            " --benchmark-dir {LAD}/benchmarks " + CALIBRATION_ARG + " > {log} 2>&1"

    # The change ladder (`snakemake -j2 change_ladder`): ladder.change_cases beside the ladder's
    # case at the rungs ladder.change_particle_scale, on the same packings; every change the
    # claims judge is read per packing at each rung's own calibrated horizon and carried to
    # scale 1, its deviation at the profile's scale written as change_discretisation.csv.
    rule change_ladder:
        input:
            runs=list(CHANGE_RUNS.values()),
            **CALIBRATION_INPUT,
        output:
            csv=f"{LAD}/change/change_ladder.csv",
            md=f"{LAD}/change/change_ladder.md",
            disc=f"{LAD}/change/change_discretisation.csv",
        params:
            config=CFG,
            runs=" ".join(f"--run {n}={p}" for n, p in CHANGE_RUNS.items()),
            settings=json.dumps({k: v for k, v in LAD_STUDY.to_dict().items() if not k.startswith("anchor_")},
                                sort_keys=True),
        log:
            f"{LAD}/logs/change_ladder.log",
        shell:
            "MPLBACKEND=Agg leakdem change-ladder --config {params.config} {params.runs} --out-dir {LAD}/change"
            " > {log} 2>&1"

    # The anchor (`snakemake -j2 anchor`): the case at ladder.anchor_particle_scale against the
    # ladder's prediction at every paper time. Hours at scale 1: its checkpoints (every
    # ladder.anchor_checkpoint_interval) carry a stopped run over; while it runs,
    # `leakdem anchor ... --anchor-work-dir results/<profile>/ladder/work/anchor-s1` reads
    # how far it has got.
    (ANCHOR_NAME,) = ANCHOR_PLAN

    rule anchor:
        input:
            runs=list(LAD_RUNS.values()),
            anchor=_ladder_reused(ANCHOR_NAME) or f"{LAD}/cases/{ANCHOR_NAME}.h5",
        output:
            md=f"{LAD}/anchor/anchor.md",
            csv=f"{LAD}/anchor/anchor.csv",
            png=f"{LAD}/anchor/anchor.png",
        params:
            config=CFG,
            runs=" ".join(f"--run {n}={p}" for n, p in LAD_RUNS.items()),
            settings=json.dumps(LAD_STUDY.to_dict(), sort_keys=True),
        log:
            f"{LAD}/logs/anchor.log",
        shell:
            "MPLBACKEND=Agg leakdem anchor --config {params.config} {params.runs} --anchor {input.anchor}"
            " --benchmark-dir {LAD}/benchmarks --out-dir {LAD}/anchor > {log} 2>&1"
