# Per study, under results/studies/<study>/: the sweep table, index.md (points, parameters,
# Table 2 values) and each point under its readable name (a relative link).


rule study_tables:
    """One row per point of a study: the parameters that vary, then every fitted value with
    its interval (e.g. 2B against k for a stiffness sweep); and the study's index."""
    input:
        # the study's names and seed set; any change of them changes the fits too
        record=ancient(STUDY_RECORD),
        fits=lambda wc: study_fits(wc.study),
        params=lambda wc: [PARAMS_FILE.format(point=p) for p in STUDIES[wc.study]],
    output:
        md=SWEEP_TABLE,
        csv=report(
            "results/studies/{study}/sweep.csv",
            caption="../report/sweep.rst",
            category="Sweeps",
            labels={"study": "{study}"},
        ),
        index=STUDY_INDEX,
    log:
        "results/logs/studies/{study}/study_tables.log",
    benchmark:
        "results/benchmarks/studies/{study}/study_tables.tsv"
    conda:
        "../envs/biaxial.yaml"
    shell:
        "biaxial tables --study {input.record} --results results "
        "--out {output.md} --index {output.index} > {log} 2>&1"
        + on_failure("study tables", "study {wildcards.study}")


rule study_point:
    """A point of a study under its readable name: a relative link to the point's results
    for the study's seeds."""
    input:
        fit=lambda wc: study_point_fit(wc.study, wc.name),
    output:
        directory(STUDY_POINT),
    log:
        "results/logs/studies/{study}/{name}.log",
    params:
        target=lambda wc: study_point_target(wc.study, wc.name),
    run:
        relative_link(params.target, output[0])


# a point named study.yaml would be the record's file: the record wins
ruleorder: study_record > study_point


rule study_record:
    """Where a study's links come from (the config files, the seed set, the point of each
    name): another config that would repoint them is refused."""
    output:
        STUDY_RECORD,
    log:
        "results/logs/studies/{study}/study_record.log",
    params:
        # the record's config files are not a parameter: another config that agrees with
        # the study (the same seeds and points) leaves it as it is
        seed_set=lambda wc: SEED_SET[wc.study],
        points=lambda wc: study_record(wc.study)["points"],
    run:
        write_yaml(
            study_record(wildcards.study),
            output[0],
            f"# the study {wildcards.study}: made by these config files, of these points\n",
        )
