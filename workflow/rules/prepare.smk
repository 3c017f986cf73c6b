# Stress-controlled preparation of one packing per preparation and seed (paper section 2.5),
# shared by every point with the same preparation parameters.


rule warmup:
    """Compile and cache the numba kernels once, so that the many small jobs after it load
    them instead of each compiling them: a tiny preparation, both protocols, and the
    quasi-static loading (the minimiser's kernel, also that of `prepare.method: minimise`).
    """
    output:
        packing="results/warmup/packing.nc",
        isotropic="results/warmup/isotropic.nc",
        quasistatic="results/warmup/quasistatic.nc",
        shear=WARM,
    log:
        "results/logs/warmup.log",
    params:
        commands=lambda wc, output: [
            ["prepare", "--seed", "1", *WARMUP_SMALL, "--out", output.packing],
            [
                "run",
                "--protocol",
                "isotropic",
                "--packing",
                output.packing,
                *WARMUP_SMALL,
                "--set",
                "isotropic.duration=0.005",
                "--out",
                output.isotropic,
            ],
            [
                "run",
                "--protocol",
                "shear",
                "--packing",
                output.packing,
                *WARMUP_SMALL,
                "--set",
                "shear.duration=0.005",
                "--out",
                output.shear,
            ],
            [
                "run",
                "--protocol",
                "shear",
                "--packing",
                output.packing,
                *WARMUP_SMALL,
                "--set",
                "loading=quasistatic",
                "--out",
                output.quasistatic,
            ],
        ],
    run:
        run_biaxial(params.commands, log[0], "warm-up", "the numba kernels")


rule prepare:
    """One random packing relaxed to the isotropic pressure p0 (studies.yaml lists the
    points of each packing under `packings`)."""
    input:
        params=PACKING_PARAMS,
        warm=ancient(WARM),
    output:
        PACKING,
    log:
        "results/logs/packings/{prep}/seed{seed}.log",
    params:
        command=lambda wc, input, output: [
            "prepare",
            "--seed",
            wc.seed,
            "--config",
            input.params,
            "--out",
            output[0],
            "--failure-record",
        ],
        # a rerun retries a realization whose last attempt failed: this number changed
        failed_attempts=failed_attempts_of(PACKING),
    run:
        run_biaxial(
            [params.command],
            log[0],
            "prepare",
            f"packing {wildcards.prep}, seed {wildcards.seed}",
        )
