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
    params:
        command=lambda wc, input, output: [
            "run",
            "--protocol",
            wc.protocol,
            "--packing",
            input.packing[0],
            "--config",
            input.params,
            "--out",
            output[0],
            "--failure-record",
        ],
        # a rerun retries a realization whose last attempt failed: this number changed
        failed_attempts=failed_attempts_of(RUN),
    run:
        run_biaxial(
            [params.command],
            log[0],
            f"run {wildcards.protocol}",
            f"point {wildcards.point}, seed {wildcards.seed}",
        )
