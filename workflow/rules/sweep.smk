# Parameter sweep (`snakemake sweep`, config section `sweep`): every defect width with
# every water level, sweep.replicates runs each, as ordinary case jobs (common.smk adds
# them to the case table, so points equal to an explicit case reuse its artefact), then
# one table row per run and a plot. Not part of the default target.

SWEEP_CSV = f"{R}/sweep.csv"
SWEEP_PNG = f"{R}/sweep.png"


def sweep_args():
    """``--case NAME=artefact`` for every sweep case and replicate, in the sweep's order."""
    return " ".join(f"--case {name}={R}/cases/{k}.h5" for name, keys in SWEEP_KEYS.items() for k in keys)


if not SWEEP_KEYS:

    rule sweep:
        run:
            raise ValueError("bad input: sweep.defect_widths and sweep.gwls are empty; "
                             "give both in the profile to run a sweep")

else:

    rule sweep:
        input:
            SWEEP_FILES,
        output:
            csv=SWEEP_CSV,
            png=SWEEP_PNG,
        params:
            cases=sweep_args(),
        threads: 1
        resources:
            mem_mb=SMALL_MEM_MB,
            runtime=10,
        log:
            f"{R}/logs/sweep.log",
        benchmark:
            f"{R}/benchmarks/sweep.tsv"
        shell:
            "MPLBACKEND=Agg leakdem sweep {params.cases} --csv {output.csv} --out {output.png} > {log} 2>&1"
