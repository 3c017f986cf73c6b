# The accuracy study: numerical knobs swept one at a time around the baseline (the paper's
# settings), every deviation paired seed by seed against its reference on the same packings,
# total errors against the converged quasi-static method, stability maps, charts, tables and
# results/accuracy/REPORT.md.
#
#   snakemake accuracy --cores 2 --configfile config/accuracy.yaml         # N = 1000, ~1 h
#   snakemake accuracy --cores 2 --configfile config/accuracy-quick.yaml   # reduced, minutes
#
# The `accuracy:` block (checked against src/biaxial/accuracy/accuracy.schema.yaml) makes the
# knob points; they are registered here as points of the workflow, so the ordinary prepare and
# run rules make their packings (shared by every point with the same preparation) and runs.
# The report stacks the run files itself and refits every point (the config's `fit:`
# settings), because a fit that fails at a careless setting is a result, not an error.

ACCURACY_DIR = "results/accuracy"
ACCURACY_MANIFEST = ACCURACY_DIR + "/study.yaml"
ACCURACY_STABILITY = ACCURACY_DIR + "/stability.csv"
ACCURACY_REPORT = ACCURACY_DIR + "/REPORT.md"
ACCURACY_CHARTS = ("error_vs_cost", "rate_dependence", "stability_map", "minimiser_stability")
ACCURACY_TABLES = ("accuracy", "deviations", "totals", "cost", "statistics", "realizations",
                   "curves", "failures", "cheapest", "paper_error")

if "accuracy" in config:
    from biaxial.accuracy import settings as accuracy_settings
    from biaxial.accuracy import study as accuracy_study

    try:
        ACCURACY_SETTINGS = accuracy_settings.from_config(config)
        ACCURACY_STUDIES = accuracy_settings.studies(ACCURACY_SETTINGS)
    except ParameterError as exc:
        raise WorkflowError(f"config: {exc}") from None

    def register_accuracy_point(values, where):
        """Check a knob point like any study point and make it known to the point rules."""
        check_parameters(values, where)
        full = biaxial_params.validate(values)
        point = biaxial_points.point_id(full)
        prep = biaxial_points.preparation_id(full)
        POINTS.setdefault(point, full)
        PREPARATION[point] = prep
        PREPARATIONS.setdefault(prep, biaxial_params.preparation_parameters(full))
        if point not in PREPARATION_POINTS.setdefault(prep, []):
            PREPARATION_POINTS[prep].append(point)
        return point

    for _name, _study in ACCURACY_STUDIES.items():
        for _number, _values in enumerate(_study["points"], start=1):
            register_accuracy_point(_values, f"accuracy study {_name!r}, point {_number}")

    def accuracy_file(kind, point, seed):
        """The file of a point and seed the report reads: its runs, its packing, the
        benchmarks of the jobs that made them."""
        if kind in PROTOCOLS:
            return RUN.format(point=point, protocol=kind, seed=seed)
        if kind == "packing":
            return PACKING.format(prep=PREPARATION[point], seed=seed)
        if kind == "bench_prepare":
            return f"results/benchmarks/packings/{PREPARATION[point]}/seed{seed}.tsv"
        protocol = kind.removeprefix("bench_")
        return f"results/benchmarks/{point}/run/{protocol}/seed{seed}.tsv"

    try:
        ACCURACY_CONTENT = accuracy_study.build_manifest(
            ACCURACY_SETTINGS, config.get("fit", {}), accuracy_file
        )
    except ParameterError as exc:
        raise WorkflowError(f"config: {exc}") from None
    ACCURACY_INPUTS = sorted(
        {
            path
            for entry in ACCURACY_CONTENT["points"].values()
            for kind in ("isotropic", "shear", "packing")
            for path in entry["files"][kind]
        }
    )

    localrules:
        accuracy,
        accuracy_manifest,

    rule accuracy_manifest:
        """Knobs, their points, references, seeds and files: the report's index."""
        output:
            ACCURACY_MANIFEST,
        params:
            content=ACCURACY_CONTENT,
        run:
            from biaxial.accuracy.study import manifest_text
            from biaxial.files import write_text

            write_text(manifest_text(params.content), output[0])

    rule accuracy_stability:
        """Largest stable and accurate steps: dt of the dynamic method (two discs, a dense
        packing), dt_max and the strain step of the minimiser."""
        input:
            manifest=ACCURACY_MANIFEST,
            warm=ancient(WARM),
        output:
            probes=ACCURACY_STABILITY,
            limits=ACCURACY_DIR + "/stability_limits.csv",
            minimiser=ACCURACY_DIR + "/stability_minimiser.csv",
            minimiser_limits=ACCURACY_DIR + "/stability_minimiser_limits.csv",
        log:
            "results/logs/accuracy/stability.log",
        benchmark:
            "results/benchmarks/accuracy/stability.tsv"
        shell:
            "biaxial accuracy stability --manifest {input.manifest} --out {output.probes}"
            " > {log} 2>&1"
            " || {{ rc=$?; echo 'accuracy stability failed (exit '$rc'); log: {log}' >&2; tail -n 3 {log} >&2; exit $rc; }}"

    rule accuracy_report:
        """Paired deviations, totals against the quasi-static limit, cost, charts, the
        cheapest settings per target, REPORT.md."""
        input:
            manifest=ACCURACY_MANIFEST,
            stability=ACCURACY_STABILITY,
            files=ACCURACY_INPUTS,
        output:
            report=ACCURACY_REPORT,
            charts=[f"{ACCURACY_DIR}/{name}.{ext}" for name in ACCURACY_CHARTS for ext in ("png", "pdf")],
            tables=[f"{ACCURACY_DIR}/{name}.{ext}" for name in ACCURACY_TABLES for ext in ("md", "csv")],
        log:
            "results/logs/accuracy/report.log",
        benchmark:
            "results/benchmarks/accuracy/report.tsv"
        params:
            outdir=ACCURACY_DIR,
        shell:
            "biaxial accuracy report --manifest {input.manifest} --stability {input.stability}"
            " --outdir {params.outdir} > {log} 2>&1"
            " || {{ rc=$?; echo 'accuracy report failed (exit '$rc'); log: {log}' >&2; tail -n 3 {log} >&2; exit $rc; }}"

    rule accuracy:
        """Target: the whole accuracy study (`snakemake database` then adds its table)."""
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
