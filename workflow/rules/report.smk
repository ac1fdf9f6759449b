# Figures 4-18 and V1-V4, the claims table (C1-C14) and the report, all read from the artefacts.


rule figures:
    input:
        bed=BED,
        shear=SHEAR,
        cases=CASE_FILES,
    output:
        FIGURE_FILES,
    params:
        config=CFG,
        cases=case_args(),
        outdir=FIGURE_DIR,
    threads: 1
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=report_runtime,
    log:
        f"{R}/logs/figures.log",
    benchmark:
        f"{R}/benchmarks/figures.tsv"
    shell:
        "MPLBACKEND=Agg leakdem figures --config {params.config} --bed {input.bed}"
        " --shear {input.shear} {params.cases} --out-dir {params.outdir} > {log} 2>&1"


# The particle-size ladder's discretisation errors (`snakemake -j2 ladder`) enter the claims'
# uncertainty: this profile's own when its ladder has been run, else the committed run output
# docs/runs/discretisation.csv (its source column names the ladder that measured it; claims.md
# says which table it used). They are not an input, so asking for the claims never starts the
# ladder's hours of runs (rerun the claims after it: --forcerun claims).
# The change ladder's table (`snakemake -j2 change_ladder`: each change's own error) is read
# the same way, beside it.
CLAIMS_DISCRETISATION = f"{R}/ladder/discretisation.csv"
SHIPPED_DISCRETISATION = "docs/runs/discretisation.csv"
CLAIMS_CHANGE_DISCRETISATION = f"{R}/ladder/change/change_discretisation.csv"
SHIPPED_CHANGE_DISCRETISATION = "docs/runs/change_discretisation.csv"
PEAK_LOCATION = f"{R}/peak_location.md"


def claims_discretisation(wc):
    args = []
    for own, shipped in ((CLAIMS_DISCRETISATION, SHIPPED_DISCRETISATION),
                         (CLAIMS_CHANGE_DISCRETISATION, SHIPPED_CHANGE_DISCRETISATION)):
        for path in (own, shipped):
            if os.path.exists(path):
                args.append(f"--discretisation {path}")
                break
    return " ".join(args)


rule claims:
    input:
        bed=BED,
        shear=SHEAR,
        cases=CASE_FILES,
        **CALIBRATION_INPUT,
    output:
        csv=CLAIMS,
        md=CLAIMS_MD,
        plot=CLAIMS_PLOT,
        peak_location=PEAK_LOCATION,
    params:
        config=CFG,
        calibration=CALIBRATION_ARG,
        cases=case_args(),
        discretisation=claims_discretisation,
    threads: 1
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=report_runtime,
    log:
        f"{R}/logs/claims.log",
    benchmark:
        f"{R}/benchmarks/claims.tsv"
    shell:
        "leakdem claims --config {params.config} --bed {input.bed} --shear {input.shear}"
        " {params.calibration} {params.cases} {params.discretisation} --csv {output.csv} --md {output.md}"
        " --plot {output.plot} --peak-location {output.peak_location} > {log} 2>&1"


rule report:
    input:
        bed=BED,
        shear=SHEAR,
        cases=CASE_FILES,
        **CALIBRATION_INPUT,
        claims=CLAIMS,
        figures=FIGURE_FILES,
    output:
        REPORT,
    params:
        config=CFG,
        calibration=CALIBRATION_ARG,
        cases=case_args(),
        figdir=FIGURE_DIR,
        benchmarks=f"{R}/benchmarks",
    threads: 1
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=report_runtime,
    log:
        f"{R}/logs/report.log",
    benchmark:
        f"{R}/benchmarks/report.tsv"
    shell:
        "leakdem report --config {params.config} --bed {input.bed} --shear {input.shear}"
        " {params.calibration} {params.cases} --claims {input.claims} --figures-dir {params.figdir}"
        " --benchmarks {params.benchmarks} --out {output} > {log} 2>&1"
