# Leakage cases (paper Table 3): one job per distinct (opening, water level, replicate);
# cases with equal settings (case 6 = case 2) share the artefact.


rule case:
    input:
        bed=BED,
    output:
        f"{R}/cases/{{key}}.h5",
    params:
        config=CFG,
        case=lambda wc: Untracked(KEY_CASE[wc.key]),
        replicate=lambda wc: parse_case_key(wc.key)["replicate"],
        settings=lambda wc: case_settings(wc.key),
    threads: 1
    log:
        f"{R}/logs/cases/{{key}}.log",
    benchmark:
        f"{R}/benchmarks/cases/{{key}}.tsv"
    shell:
        ENV + " leakdem case --config {params.config} --bed {input.bed} --case {params.case}"
        " --replicate {params.replicate} --out {output} > {log} 2>&1"
