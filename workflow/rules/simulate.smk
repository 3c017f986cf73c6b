# Isotropic compression and pure shear, both from the same packing of a point and seed.


rule run:
    """One half-cosine strain ramp (protocol isotropic or shear) from a prepared packing."""
    input:
        params=PARAMS_FILE,
        packing=PACKING,
        warm=ancient(WARM),
    output:
        RUN,
    log:
        LOGS + "/{point}/run/{protocol}/seed{seed}.log",
    benchmark:
        BENCHMARKS + "/{point}/run/{protocol}/seed{seed}.tsv"
    shell:
        "biaxial run --protocol {wildcards.protocol} --packing {input.packing}"
        " --config {input.params} --out {output} > {log} 2>&1" + on_failure("run {wildcards.protocol}")
