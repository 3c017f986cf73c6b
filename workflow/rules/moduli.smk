# The linear response of each packing (`biaxial moduli`) for the studies whose `protocols:`
# list moduli: one file of scalar moduli per point and seed, gathered as the runs are.


rule moduli:
    """The rate-free small-strain moduli of a point's packing: relaxed to force balance,
    then one sparse solve of the Hessian per box strain (docs/linear-response.md)."""
    input:
        params=PARAMS_FILE,
        packing=lambda wc: packings_of(wc.point, [wc.seed]),
        warm=ancient(WARM),
    output:
        MODULI_RUN,
    log:
        "results/logs/{point}/run/moduli/seed{seed}.log",
    params:
        command=lambda wc, input, output: [
            "moduli",
            "--packing",
            input.packing[0],
            "--config",
            input.params,
            "--out",
            output[0],
            "--failure-record",
        ],
        # a rerun retries a realization whose last attempt failed: this number changed
        failed_attempts=failed_attempts_of(MODULI_RUN),
    run:
        run_biaxial(
            [params.command],
            log[0],
            "moduli",
            f"point {wildcards.point}, seed {wildcards.seed}",
        )
