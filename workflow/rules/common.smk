# Study points, seeds and paths shared by all rules.

from snakemake.exceptions import WorkflowError

from biaxial import params as biaxial_params
from biaxial import points as biaxial_points
from biaxial.errors import ParameterError


def validation_summary(exc):
    """The lines of a snakemake validation error that name the key and the problem."""
    lines = str(exc).splitlines()
    keep = [l.strip() for l in lines if l.startswith("ValidationError")]
    keep += [f"{l.strip()} {n.strip()}" for l, n in zip(lines, lines[1:] + [""]) if l.startswith("On instance")]
    return "; ".join(keep) or str(exc)


def expand_config(config):
    """Validate the base parameters and every point of every study against the package's
    parameter schema; return the points by id, the studies' point ids, and the seeds."""
    config["parameters"] = dict(config["parameters"] or {})
    try:
        validate(dict(config["parameters"]), str(biaxial_params.schema_path()))
    except WorkflowError as exc:
        raise WorkflowError(f"config: parameters: {validation_summary(exc)}") from None
    for name, study in config["studies"].items():
        try:
            candidates = biaxial_points.study_points(config["parameters"], study)
        except ParameterError as exc:
            raise WorkflowError(f"config: study {name!r}: {exc}") from None
        for number, candidate in enumerate(candidates, start=1):
            try:
                validate(candidate, str(biaxial_params.schema_path()))
            except WorkflowError as exc:
                raise WorkflowError(
                    f"config: study {name!r}, point {number}: {validation_summary(exc)}"
                ) from None
    try:
        found, members = biaxial_points.expand_studies(config["parameters"], config["studies"])
        seeds = biaxial_points.seed_list(config["seeds"])
    except ParameterError as exc:
        raise WorkflowError(f"config: {exc}") from None
    return found, members, seeds


POINTS, STUDIES, SEEDS = expand_config(config)
PROTOCOLS = biaxial_points.PROTOCOLS
RESULTS = "results"
POINT_DIR = RESULTS + "/points/{point}"
PARAMS_FILE = POINT_DIR + "/params.yaml"
PACKING = POINT_DIR + "/packings/seed{seed}.nc"
RUN = POINT_DIR + "/runs/{protocol}/seed{seed}.nc"
ENSEMBLE = POINT_DIR + "/ensemble_{protocol}.nc"
FIT = POINT_DIR + "/fit.json"
PREDICT = POINT_DIR + "/predict.nc"
MANIFEST = RESULTS + "/studies.yaml"
DATABASE = RESULTS + "/experiments.sqlite"
WARM_DIR = RESULTS + "/warmup"
WARM = WARM_DIR + "/shear.nc"  # the warm-up's last output
LOGS = RESULTS + "/logs"
BENCHMARKS = RESULTS + "/benchmarks"


wildcard_constraints:
    point="[0-9a-f]{12}",
    seed=r"\d+",
    protocol="|".join(PROTOCOLS),


def on_failure(stage, seeded=True):
    """Shell suffix: if the command fails, say which stage, point, seed and log, and show the
    log's last lines (the `biaxial` one-line error), keeping the exit code."""
    which = "point {wildcards.point}" + (", seed {wildcards.seed}" if seeded else "")
    return (
        " || {{ rc=$?; echo '" + stage + " failed for " + which + " (exit '$rc'); log: {log}' >&2;"
        " tail -n 3 {log} >&2; exit $rc; }}"
    )


def point_values(point):
    """The parameter set of a point of the config (a clear error for an unknown id)."""
    if point not in POINTS:
        raise WorkflowError(f"point {point} is in no study of the config (its parameters are unknown)")
    return POINTS[point]


def runs_of(point, protocol):
    return expand(RUN, point=point, protocol=protocol, seed=SEEDS)


def ensembles_of(point):
    return {p: ENSEMBLE.format(point=point, protocol=p) for p in PROTOCOLS}


localrules:
    all,
    point_params,
    manifest,


rule point_params:
    """The full parameter set of a study point, flat dotted keys (a `--config` file)."""
    output:
        PARAMS_FILE,
    benchmark:
        BENCHMARKS + "/{point}/params.tsv"
    params:
        values=lambda wc: point_values(wc.point),
    run:
        import yaml

        from biaxial.files import write_text

        header = f"# parameters of study point {wildcards.point} (id = hash of this full set)\n"
        write_text(header + yaml.safe_dump(dict(params.values), sort_keys=True), output[0])


rule manifest:
    """Which points each study holds, with seeds and protocols: the database's index."""
    output:
        MANIFEST,
    benchmark:
        BENCHMARKS + "/manifest.tsv"
    params:
        content={"seeds": SEEDS, "protocols": list(PROTOCOLS), "studies": STUDIES},
    run:
        import yaml

        from biaxial.files import write_text

        write_text(yaml.safe_dump(dict(params.content), sort_keys=False), output[0])
