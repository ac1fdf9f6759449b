# The studies that read a finished profile's artefacts, as targets (leakdem.studies): each
# reruns when an artefact it reads changes, and only it. `snakemake -j2 shoulder_height`,
# `snakemake -j2 pfc_circles`, `snakemake -j2 inflow_mesh` (the last after `convergence`).
# Not part of the default target.

# The baseline's packings: the cases of the baseline (case 2) on every bed seed.
STUDY_BASELINE = [f"{R}/cases/{k}.h5" for k in CASE_KEYS.get("2", [])]


rule shoulder_height:
    input:
        STUDY_BASELINE,
    output:
        f"{R}/shoulder_height.md",
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=20,
    log:
        f"{R}/logs/shoulder_height.log",
    shell:
        "MPLBACKEND=Agg python benchmarks/shoulder_height.py {input} --out {output} > {log} 2>&1"


rule pfc_circles:
    input:
        CASE_FILES,
    output:
        f"{R}/pfc_circles.md",
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=20,
    log:
        f"{R}/logs/pfc_circles.log",
    shell:
        "leakdem pfc-circles --folder {R} --out {output} > {log} 2>&1"


rule inflow_mesh:
    input:
        base=STUDY_BASELINE[:1],
        variants=[f"{R}/convergence/cases/mesh_factor-0.5.h5", f"{R}/convergence/cases/mesh_factor-0.25.h5"],
    output:
        f"{R}/inflow_mesh.md",
    resources:
        mem_mb=ARTEFACT_MEM_MB,
        runtime=60,
    log:
        f"{R}/logs/inflow_mesh.log",
    shell:
        "python benchmarks/inflow_mesh.py --config {CFG} --case {input.base} {input.variants} --times 0 3 end"
        " --out {output} > {log} 2>&1"
