# The experiment database, rebuilt whole from the files (the only writer of it).


rule database:
    input:
        manifest=MANIFEST,
        runs=[runs_of(point, protocol) for point in POINTS for protocol in PROTOCOLS],
        ensembles=[ensembles_of(point)[protocol] for point in POINTS for protocol in PROTOCOLS],
        fits=[FIT.format(point=point) for point in POINTS],
        params=[PARAMS_FILE.format(point=point) for point in POINTS],
    output:
        DATABASE,
    log:
        LOGS + "/database.log",
    benchmark:
        BENCHMARKS + "/database.tsv"
    shell:
        "biaxial db build --manifest {input.manifest} --out {output} > {log} 2>&1"
        " || {{ rc=$?; echo 'database failed (exit '$rc'); log: {log}' >&2; tail -n 3 {log} >&2; exit $rc; }}"
