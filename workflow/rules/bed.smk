# The equilibrated bed (paper Figure 4), shared by every case of the profile.


rule bed:
    output:
        BED,
    params:
        config=CFG,
        settings=settings(*SCENE, drop=SCENE_DROP),
    threads: 2
    log:
        f"{R}/logs/bed.log",
    benchmark:
        f"{R}/benchmarks/bed.tsv"
    shell:
        ENV + " leakdem bed --config {params.config} --out {output} > {log} 2>&1"
