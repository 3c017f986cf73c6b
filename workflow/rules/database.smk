# The experiment database, rebuilt whole from the files (the only writer of it).


rule database:
    input:
        manifest=MANIFEST,
        packings=[
            packings_of(p, STUDY_SEEDS[study])
            for study in STUDIES
            for p in STUDIES[study]
        ],
        runs=[
            runs_of(p, protocol, STUDY_SEEDS[study])
            for study in STUDIES
            for p in STUDIES[study]
            for protocol in [*PROTOCOLS, *PATHS]
        ],
        ensembles=[
            ENSEMBLE.format(point=p, seedset=s, protocol=protocol)
            for p, s in ENSEMBLE_SETS
            for protocol in [*PROTOCOLS, *PATHS]
        ],
        fits=[FIT.format(point=p, seedset=s) for p, s in ENSEMBLE_SETS],
        params=[PARAMS_FILE.format(point=p) for p in POINTS],
        accuracy=[ACCURACY_TABLE] if ACCURACY_SETTINGS else [],
    output:
        DATABASE,
    log:
        "results/logs/database.log",
    benchmark:
        "results/benchmarks/database.tsv"
    conda:
        "../envs/biaxial.yaml"
    shell:
        "biaxial db build --manifest {input.manifest} --out {output} > {log} 2>&1"
        " || {{ rc=$?; echo 'database failed (exit '$rc'); log: {log}' >&2; tail -n 3 {log} >&2; exit $rc; }}"
