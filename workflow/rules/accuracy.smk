# The accuracy study (issue 5): knobs swept one at a time around a baseline, each knob's most
# careful point as its reference, a stability map, charts and results/accuracy/REPORT.md.
#
#   snakemake accuracy --cores 2 --configfile config/accuracy.yaml         # the full study
#   snakemake accuracy --cores 1 --configfile config/accuracy-quick.yaml   # reduced, ~15 min
#
# Every knob point is an ordinary study point of the config (`studies:`), so its packings,
# runs and ensembles come from the same prepare/run/gather rules and are shared with any other
# study holding the same point. The report refits each ensemble itself (same fit settings as
# the `fit` rule) because a fit that fails at a careless setting is a result, not an error.

ACCURACY_DIR = RESULTS + "/accuracy"
ACCURACY_MANIFEST = ACCURACY_DIR + "/study.yaml"
ACCURACY_STABILITY = ACCURACY_DIR + "/stability.csv"
ACCURACY_REPORT = ACCURACY_DIR + "/REPORT.md"
ACCURACY_CHARTS = ("error_vs_cost", "curves_rms", "statistical_vs_systematic", "stability_map")

if "accuracy" in config:
    from biaxial.accuracy import settings as accuracy_settings
    from biaxial.accuracy import study as accuracy_study

    try:
        ACCURACY_CONTENT = accuracy_study.build_manifest(
            accuracy_settings.from_config(config), POINTS, STUDIES, SEEDS, config.get("fit", {})
        )
    except ParameterError as exc:
        raise WorkflowError(f"config: {exc}") from None
    ACCURACY_POINTS = list(ACCURACY_CONTENT["points"])

    localrules:
        accuracy,
        accuracy_manifest,

    rule accuracy_manifest:
        """Knobs, their points (least to most careful), references, targets: the report's index."""
        output:
            ACCURACY_MANIFEST,
        params:
            content=ACCURACY_CONTENT,
        run:
            from biaxial.accuracy.study import manifest_text
            from biaxial.files import write_text

            write_text(manifest_text(params.content), output[0])

    rule accuracy_stability:
        """Largest stable and largest accurate dt_fraction: two discs and a dense packing."""
        input:
            manifest=ACCURACY_MANIFEST,
            warm=ancient(WARM),
        output:
            probes=ACCURACY_STABILITY,
            limits=ACCURACY_DIR + "/stability_limits.csv",
        log:
            LOGS + "/accuracy/stability.log",
        benchmark:
            BENCHMARKS + "/accuracy/stability.tsv"
        shell:
            "biaxial accuracy stability --manifest {input.manifest} --out {output.probes}"
            " > {log} 2>&1"
            " || {{ rc=$?; echo 'accuracy stability failed (exit '$rc'); log: {log}' >&2; tail -n 3 {log} >&2; exit $rc; }}"

    rule accuracy_report:
        """Errors against the references, cost, Pareto fronts, charts, recommendation, REPORT.md."""
        input:
            manifest=ACCURACY_MANIFEST,
            stability=ACCURACY_STABILITY,
            ensembles=[ensembles_of(point)[protocol] for point in ACCURACY_POINTS for protocol in PROTOCOLS],
            packings=[expand(PACKING, point=point, seed=SEEDS) for point in ACCURACY_POINTS],
        output:
            report=ACCURACY_REPORT,
            charts=[f"{ACCURACY_DIR}/{name}.{ext}" for name in ACCURACY_CHARTS for ext in ("png", "pdf")],
            tables=[f"{ACCURACY_DIR}/{name}.csv" for name in ("deviations", "curves", "cost", "statistics", "recommendation", "phi", "failures")],
        log:
            LOGS + "/accuracy/report.log",
        benchmark:
            BENCHMARKS + "/accuracy/report.tsv"
        params:
            points_dir=RESULTS + "/points",
            outdir=ACCURACY_DIR,
        shell:
            "biaxial accuracy report --manifest {input.manifest} --stability {input.stability}"
            " --points-dir {params.points_dir} --outdir {params.outdir} > {log} 2>&1"
            " || {{ rc=$?; echo 'accuracy report failed (exit '$rc'); log: {log}' >&2; tail -n 3 {log} >&2; exit $rc; }}"

    rule accuracy:
        """Target: the whole accuracy study."""
        input:
            ACCURACY_REPORT,

else:

    rule accuracy:
        """Target without an `accuracy:` block: say which config to use."""
        run:
            raise WorkflowError(
                "the config has no 'accuracy:' block; run "
                "snakemake accuracy --cores 2 --configfile config/accuracy.yaml"
            )
