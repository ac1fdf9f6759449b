# The equilibrated bed (paper Figure 4), shared by every case of the profile; with
# contact.source calibrated, of the calibration's micro-parameters.


rule bed:
    input:
        **CALIBRATION_INPUT,
    output:
        BED,
    params:
        config=CFG,
        calibration=CALIBRATION_ARG,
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
