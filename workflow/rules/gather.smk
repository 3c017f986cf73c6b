# One ensemble per point, seed set and protocol: the seeds' runs stacked on `realization`,
# with mean and std.


rule gather:
    input:
        lambda wc: runs_of(wc.point, wc.protocol, seed_set_seeds(wc.seedset)),
    output:
        ENSEMBLE,
    log:
        "results/logs/{point}/{seedset}/gather/{protocol}.log",
    benchmark:
        "results/benchmarks/{point}/{seedset}/gather/{protocol}.tsv"
    conda:
        "../envs/biaxial.yaml"
    shell:
        "biaxial gather --out {output} {input} > {log} 2>&1"
        + on_failure(
            "gather {wildcards.protocol}",
            "point {wildcards.point}, {wildcards.seedset}",
        )
