# Direct shear (paper Figure 5, claim C1): one job per normal stress (the middle one
# also runs the half-rate check when shear.rate_check), then the Mohr-Coulomb fit.


rule shear_test:
    output:
        f"{R}/shear/sigma_{{sigma}}.h5",
    params:
        config=CFG,
        settings=settings("particles", "contact", "dem", "bed", "shear",
                          drop=SCENE_DROP + ("shear.normal_stresses",)),
    threads: 1
    # 10-40 s measured; the box is fixed in mean diameters, so this holds at every scale.
    resources:
        mem_mb=SMALL_MEM_MB,
        runtime=lambda wc, attempt: 20 * attempt,
    log:
        f"{R}/logs/shear/sigma_{{sigma}}.log",
    benchmark:
        f"{R}/benchmarks/shear/sigma_{{sigma}}.tsv"
    shell:
        ENV + " leakdem shear --config {params.config} --sigma-n {wildcards.sigma}"
        " --threads {threads} --out {output} > {log} 2>&1"


rule shear_fit:
    input:
        SHEAR_TESTS,
    output:
        SHEAR,
    threads: 1
    resources:
        mem_mb=SMALL_MEM_MB,
        runtime=10,
    log:
        f"{R}/logs/shear_fit.log",
    benchmark:
        f"{R}/benchmarks/shear_fit.tsv"
    shell:
        "leakdem shear --fit {input} --out {output} > {log} 2>&1"
