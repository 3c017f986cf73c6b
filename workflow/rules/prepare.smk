# Stress-controlled preparation of one packing per point and seed (paper section 2.5).


rule warmup:
    """Compile and cache the numba kernels once, so that the many small jobs after it load
    them instead of each compiling them: a tiny preparation and both protocols."""
    output:
        packing=WARM_DIR + "/packing.nc",
        isotropic=WARM_DIR + "/isotropic.nc",
        shear=WARM,
    log:
        LOGS + "/warmup.log",
    benchmark:
        BENCHMARKS + "/warmup.tsv"
    params:
        small="--set n_particles=32 --set n_samples=3",
    shell:
        "(biaxial prepare --seed 1 {params.small} --out {output.packing}"
        " && biaxial run --protocol isotropic --packing {output.packing} {params.small}"
        " --set isotropic.duration=0.005 --out {output.isotropic}"
        " && biaxial run --protocol shear --packing {output.packing} {params.small}"
        " --set shear.duration=0.005 --out {output.shear}) > {log} 2>&1"
        " || {{ rc=$?; echo 'warm-up failed (exit '$rc'); log: {log}' >&2; tail -n 3 {log} >&2; exit $rc; }}"


rule prepare:
    """One random packing relaxed to the isotropic pressure p0."""
    input:
        params=PARAMS_FILE,
        warm=ancient(WARM),
    output:
        PACKING,
    log:
        LOGS + "/{point}/prepare/seed{seed}.log",
    benchmark:
        BENCHMARKS + "/{point}/prepare/seed{seed}.tsv"
    shell:
        "biaxial prepare --seed {wildcards.seed} --config {input.params} --out {output}"
        " > {log} 2>&1" + on_failure("prepare")
