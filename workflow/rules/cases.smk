# Leakage cases (paper Table 3): one job per distinct (opening, water level, replicate);
# cases with equal settings (case 6 = case 2) share the artefact. Checkpoints go to
# results/<profile>/work/<key>/. A job that finds its own valid checkpoint there (same
# settings, bed and source revision) resumes from it (--auto-resume): a cluster retry
# (`retries:` in profiles/*), a job killed at its wall time or a restarted Snakemake goes
# on from the last checkpoint instead of from the start; the result is the same.


rule case:
    input:
        bed=lambda wc: bed_of(parse_case_key(wc.key)["replicate"]),
        **CALIBRATION_INPUT,
        **LAYER_CALIBRATION_INPUT,
    output:
        f"{R}/cases/{{key}}.h5",
    params:
        config=CFG,
        calibration=CALIBRATION_ARG + LAYER_CALIBRATION_ARG,
        case=lambda wc: Untracked(KEY_CASE[wc.key]),
        # Replicate 0 is the case itself; replicate k runs on the bed of seed bed.seed + k.
        replicate=lambda wc: (f"--replicate {parse_case_key(wc.key)['replicate']}"
                              if parse_case_key(wc.key)["replicate"] else ""),
        work=lambda wc: f"{R}/work/{wc.key}",
        settings=lambda wc: case_settings(wc.key),
    threads: 1
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=case_runtime,
    log:
        f"{R}/logs/cases/{{key}}.log",
    benchmark:
        f"{R}/benchmarks/cases/{{key}}.tsv"
    shell:
        ENV + " leakdem case --config {params.config} --bed {input.bed} {params.calibration} --case {params.case}"
        " {params.replicate} --threads {threads} --work-dir {params.work} --auto-resume --out {output} > {log} 2>&1"
