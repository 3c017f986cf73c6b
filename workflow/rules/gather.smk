# One ensemble per point and protocol: all seeds stacked on `realization`, mean and std.


rule gather:
    input:
        lambda wc: runs_of(wc.point, wc.protocol),
    output:
        ENSEMBLE,
    log:
        LOGS + "/{point}/gather/{protocol}.log",
    benchmark:
        BENCHMARKS + "/{point}/gather/{protocol}.tsv"
    shell:
        "biaxial gather --out {output} {input} > {log} 2>&1" + on_failure("gather {wildcards.protocol}", seeded=False)
