# Isotropic compression and pure shear, both from the same packing of a seed.


rule run:
    """One half-cosine strain ramp (protocol isotropic or shear) from a prepared packing."""
    input:
        params=PARAMS_FILE,
        packing=lambda wc: packings_of(wc.point, [wc.seed]),
        warm=ancient(WARM),
    output:
        RUN,
    log:
        "results/logs/{point}/run/{protocol}/seed{seed}.log",
    benchmark:
        "results/benchmarks/{point}/run/{protocol}/seed{seed}.tsv"
    conda:
        "../envs/biaxial.yaml"
    shell:
        "biaxial run --protocol {wildcards.protocol} --packing {input.packing}"
        " --config {input.params} --out {output} > {log} 2>&1"
        + on_failure(
            "run {wildcards.protocol}",
            "point {wildcards.point}, seed {wildcards.seed}",
        )
