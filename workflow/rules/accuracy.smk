# The accuracy study: numerical knobs and joint settings around the baseline (the paper's
# settings), dynamic and quasi-static ramps and the linear response of the packings, every
# deviation paired seed by seed against its reference on the same packings, total errors
# against the converged quasi-static method, stability maps, charts, tables and
# results/accuracy/REPORT.md.
#
#   biaxial accuracy plan --config config/accuracy.yaml                    # its CPU and wall time
#   snakemake accuracy --cores 2 --configfile config/accuracy.yaml         # N = 1000 ... 16000
#   snakemake accuracy --cores 2 --configfile config/accuracy-quick.yaml   # reduced, minutes
#
# The `accuracy:` block makes the knob points as studies of the workflow (acc_<knob>,
# acc_baseline, acc_quasistatic: common.smk), so the ordinary rules make their packings
# (shared by every point with the same preparation) and runs, and studies.yaml and the
# database list them. The report stacks the run files itself and refits every point (the
# config's `fit:` settings), because a fit that fails at a careless setting is a result, not
# an error.

from biaxial.accuracy import plan as accuracy_plan


rule accuracy_study_plan:
    """Knobs, their points, references, seeds and files: the report's index (made again
    when the config's parameters, seeds, fit or accuracy blocks change)."""
    output:
        ACCURACY_PLAN,
    log:
        "results/logs/accuracy/study_plan.log",
    params:
        # a function: the patterns' {wildcards} are not this rule's
        command=lambda wildcards: [
            "accuracy",
            "study-plan",
            "--config-json",
            accuracy_plan_config(),
            "--packing",
            PACKING,
            "--run",
            RUN,
            "--out",
            ACCURACY_PLAN,
        ],
    run:
        run_biaxial([params.command], log[0], "the study plan", "the study")


rule accuracy_stability:
    """Largest stable and accurate steps: dt of the dynamic method (two discs, a dense
    packing), dt_max and the strain step of the minimiser."""
    input:
        plan=ACCURACY_PLAN,
        warm=ancient(WARM),
    output:
        probes="results/accuracy/stability.csv",
        limits="results/accuracy/stability_limits.csv",
        minimiser="results/accuracy/stability_minimiser.csv",
        minimiser_limits="results/accuracy/stability_minimiser_limits.csv",
    log:
        "results/logs/accuracy/stability.log",
    benchmark:
        "results/benchmarks/accuracy/stability.tsv"
    conda:
        "../envs/biaxial.yaml"
    shell:
        "biaxial accuracy stability --plan {input.plan} --out {output.probes} > {log} 2>&1"
        + on_failure("the accuracy stability map", "the study")


rule accuracy_report:
    """Paired deviations, totals against the quasi-static limit, cost, charts, the
    cheapest settings per target, REPORT.md."""
    input:
        plan=ACCURACY_PLAN,
        stability="results/accuracy/stability.csv",
        # the study plan's files: each point's packings, the ramps of the points fitted to
        # them, the moduli files of those evaluated by their linear response
        files=lambda wildcards: accuracy_plan.study_files(
            ACCURACY_SETTINGS, config.get("fit") or {}, PACKING, RUN
        ),
    output:
        report=ACCURACY_REPORT,
        charts=expand(
            "results/accuracy/{name}.{ext}",
            name=(
                "error_vs_cost",
                "rate_dependence",
                "stability_map",
                "minimiser_stability",
            ),
            ext=("png", "pdf"),
        ),
        tables=expand(
            "results/accuracy/{name}.{ext}",
            name=(
                "accuracy",
                "deviations",
                "totals",
                "cost",
                "statistics",
                "realizations",
                "curves",
                "failures",
                "cheapest",
                "paper_error",
            ),
            ext=("md", "csv"),
        ),
    log:
        "results/logs/accuracy/report.log",
    benchmark:
        "results/benchmarks/accuracy/report.tsv"
    conda:
        "../envs/biaxial.yaml"
    params:
        outdir=lambda wildcards, output: os.path.dirname(output.report),
    shell:
        "biaxial accuracy report --plan {input.plan} --stability {input.stability}"
        " --outdir {params.outdir} > {log} 2>&1"
        + on_failure("the accuracy report", "the study")


rule accuracy:
    """Target: the whole accuracy study (`snakemake database` then adds its table)."""
    input:
        accuracy_report,
