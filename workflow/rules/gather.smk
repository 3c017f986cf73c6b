# One ensemble per point, seed set and protocol: the seeds' runs stacked on `realization`,
# with mean and std; the seeds that failed are left out and named.


rule gather:
    """The runs of a point and seed set stacked into its ensemble; failure records are left
    out and named (more than max_failed_fraction of them stop the point)."""
    input:
        runs=lambda wc: runs_of(wc.point, wc.protocol, seed_set_seeds(wc.seedset)),
        params=PARAMS_FILE,
    output:
        ENSEMBLE,
    log:
        "results/logs/{point}/{seedset}/gather/{protocol}.log",
    benchmark:
        "results/benchmarks/{point}/{seedset}/gather/{protocol}.tsv"
    wildcard_constraints:
        # the runs' protocols and those of the studies' `protocols:` (moduli)
        protocol="|".join(GATHERED_PROTOCOLS),
    conda:
        "../envs/biaxial.yaml"
    params:
        fraction=MAX_FAILED,
    shell:
        "biaxial gather --config {input.params} --max-failed-fraction {params.fraction}"
        " --out {output} {input.runs} > {log} 2>&1"
        + on_failure(
            "gather {wildcards.protocol}",
            "point {wildcards.point}, {wildcards.seedset}",
        )
