# The experiment database, rebuilt whole from the files (the only writer of it).


rule database:
    """The database of every packing, run, ensemble and fit (failed seeds included, with
    their causes). Updated, not removed first: `biaxial db build` writes a temporary file and
    renames it, so a failed rebuild keeps the database it would have replaced."""
    input:
        unpack(lambda wc: DATA_FILES),
        manifest=MANIFEST,
        params=[PARAMS_FILE.format(point=p) for p in POINTS],
        accuracy=[ACCURACY_TABLE] if ACCURACY_SETTINGS else [],
    output:
        update(DATABASE),
    log:
        "results/logs/database.log",
    benchmark:
        "results/benchmarks/database.tsv"
    conda:
        "../envs/biaxial.yaml"
    shell:
        "biaxial db build --manifest {input.manifest} --out {output} > {log} 2>&1"
        " || {{ rc=$?; echo 'database failed (exit '$rc'); log: {log}' >&2; tail -n 3 {log} >&2; exit $rc; }}"
