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
    benchmark:
        "results/benchmarks/warmup.tsv"
    conda:
        "../envs/biaxial.yaml"
    params:
        small="--set n_particles=32 --set n_samples=3",
    shell:
        "(biaxial prepare --seed 1 {params.small} --out {output.packing}"
        " && biaxial run --protocol isotropic --packing {output.packing} {params.small}"
        " --set isotropic.duration=0.005 --out {output.isotropic}"
        " && biaxial run --protocol shear --packing {output.packing} {params.small}"
        " --set shear.duration=0.005 --out {output.shear}"
        " && biaxial run --protocol shear --packing {output.packing} {params.small}"
        " --set loading=quasistatic --out {output.quasistatic}) > {log} 2>&1"
        " || {{ rc=$?; echo 'warm-up failed (exit '$rc'); log: {log}' >&2; tail -n 3 {log} >&2; exit $rc; }}"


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
    benchmark:
        "results/benchmarks/packings/{prep}/seed{seed}.tsv"
    conda:
        "../envs/biaxial.yaml"
    shell:
        "biaxial prepare --seed {wildcards.seed} --config {input.params} --out {output}"
        " > {log} 2>&1"
        + on_failure("prepare", "packing {wildcards.prep}, seed {wildcards.seed}")
