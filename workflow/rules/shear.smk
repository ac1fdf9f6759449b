# Direct shear (paper Figure 5, claim C1): one job per normal stress (the middle one
# also runs the half-rate check when shear.rate_check), then the Mohr-Coulomb fit; these
# shear the contact section as written (Table 2's own angle). The calibration searches
# the micro-parameters for calibration.target_deg on the same box; with contact.source
# calibrated its artefact feeds the bed, the cases and the claims.


rule shear_test:
    output:
        f"{R}/shear/sigma_{{sigma}}.h5",
    params:
        config=CFG,
        # Table 2's contact as written, whatever contact.source says.
        settings=settings("particles", "contact", "dem", "bed", "shear",
                          drop=SCENE_DROP + ("shear.normal_stresses", "contact.source")),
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


rule calibrate:
    output:
        CALIBRATION,
    params:
        config=CFG,
        # The box, the sample, the search's start (the contact section) and the target.
        settings=settings("particles", "contact", "dem", "bed", "shear", "calibration",
                          drop=SCENE_DROP + ("contact.source",)),
    # Two cores: a trial's normal stresses are sheared two at a time (leakdem calibrate --threads).
    threads: 2
    resources:
        mem_mb=2 * SMALL_MEM_MB,
        runtime=lambda wc, attempt: calibration_minutes(attempt),
    log:
        f"{R}/logs/calibrate.log",
    benchmark:
        f"{R}/benchmarks/calibrate.tsv"
    shell:
        ENV + " leakdem calibrate --config {params.config} --threads {threads} --out {output} > {log} 2>&1"


# A ground layer with its own contact and source calibrated: the same search on a box of
# that layer's grains (radii, density), from the layer's contact values; same target.
rule calibrate_layer:
    output:
        f"{R}/calibration_layer{{k}}.h5",
    wildcard_constraints:
        k="[0-9]+",
    params:
        config=CFG,
        settings=lambda wc: settings("particles", "contact", "dem", "bed", "shear", "calibration",
                                     drop=SCENE_DROP + ("contact.source",)) + f" layer {wc.k}",
    # Two cores: a trial's normal stresses are sheared two at a time (leakdem calibrate --threads).
    threads: 2
    resources:
        mem_mb=2 * SMALL_MEM_MB,
        runtime=lambda wc, attempt: calibration_minutes(attempt),
    log:
        f"{R}/logs/calibrate_layer{{k}}.log",
    benchmark:
        f"{R}/benchmarks/calibrate_layer{{k}}.tsv"
    shell:
        ENV + " leakdem calibrate --config {params.config} --layer {wildcards.k} --threads {threads}"
        " --out {output} > {log} 2>&1"
