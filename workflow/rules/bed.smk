# The equilibrated bed (paper Figure 4), shared by every case of the profile; with
# contact.source calibrated, of the calibration's micro-parameters.


rule bed:
    input:
        **CALIBRATION_INPUT,
        **LAYER_CALIBRATION_INPUT,
    output:
        BED,
    params:
        config=CFG,
        calibration=CALIBRATION_ARG + LAYER_CALIBRATION_ARG,
        settings=settings(*SCENE, drop=SCENE_DROP),
    threads: 2
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=bed_runtime,
    log:
        f"{R}/logs/bed.log",
    benchmark:
        f"{R}/benchmarks/bed.tsv"
    shell:
        ENV + " leakdem bed --config {params.config} {params.calibration} --out {output} > {log} 2>&1"


# The beds of further realisations (leakage.replicates, cases.<name>.replicates): the same
# scene with seed bed.seed + r, so each replicate is an independent packing.
rule bed_replicate:
    input:
        **CALIBRATION_INPUT,
        **LAYER_CALIBRATION_INPUT,
    output:
        f"{R}/beds/bed_r{{r}}.h5",
    wildcard_constraints:
        r="[1-9][0-9]*",
    params:
        config=CFG,
        seed=lambda wc: RUN.bed_seed(int(wc.r)),
        calibration=CALIBRATION_ARG + LAYER_CALIBRATION_ARG,
        settings=lambda wc: settings(*SCENE, drop=SCENE_DROP) + f" seed {RUN.bed_seed(int(wc.r))}",
    threads: 2
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=bed_runtime,
    log:
        f"{R}/logs/bed_r{{r}}.log",
    benchmark:
        f"{R}/benchmarks/bed_r{{r}}.tsv"
    shell:
        ENV + " leakdem bed --config {params.config} {params.calibration} --seed {params.seed} --out {output} > {log} 2>&1"
