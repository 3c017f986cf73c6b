# Study points, packings, seed sets, result paths and the helpers of the rule files. This
# file holds no rules (Snakemake's lint: functions and rules in separate files).

import os
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from biaxial import failures as biaxial_failures
from biaxial import params as biaxial_params
from biaxial.dem.box import MIRRORED_SHEAR, PATH_PROTOCOLS
from biaxial.params import points as biaxial_points
from biaxial.errors import InputFileError, ParameterError
from biaxial.files import read_config_file, read_yaml_mapping
from biaxial.vocabulary import layout


def validation_summary(exc):
    """The lines of a snakemake validation error that name the key and the problem."""
    lines = str(exc).splitlines()
    keep = [l.strip() for l in lines if l.startswith("ValidationError")]
    keep += [
        f"{l.strip()} {n.strip()}"
        for l, n in zip(lines, lines[1:] + [""])
        if l.startswith("On instance")
    ]
    return "; ".join(keep) or str(exc)


def check_config_files(paths):
    """Every config file Snakemake read, read again by loaders that refuse a key given twice
    (biaxial.files.read_config_file): a one-line error naming the file and the key."""
    for path in paths:
        try:
            read_config_file(path)
        except InputFileError as exc:
            raise WorkflowError(f"config: {exc}") from None


def validate_config(config):
    """The workflow config against workflow/schemas/config.schema.yaml, and its `fit:`
    options against biaxial fit's own (one-line errors)."""
    from biaxial.fit.settings import FitSettings

    try:
        validate(config, "../schemas/config.schema.yaml")
    except WorkflowError as exc:
        raise WorkflowError(f"config: {validation_summary(exc)}") from None
    try:
        FitSettings.from_options(config.get("fit", {}))
    except ParameterError as exc:
        raise WorkflowError(f"config: {exc}") from None


def accuracy_studies(config):
    """The accuracy study's settings and its studies (``acc_<knob>``, ``acc_baseline``,
    ``acc_quasistatic``: explicit points with their seeds) when the config has an
    ``accuracy:`` block (checked against src/biaxial/accuracy/accuracy.schema.yaml), else
    (None, {})."""
    if "accuracy" not in config:
        return None, {}
    from biaxial.accuracy import plan as accuracy_plan

    try:
        settings = accuracy_plan.from_config(config)
        return settings, accuracy_plan.studies(settings)
    except ParameterError as exc:
        raise WorkflowError(f"config: {exc}") from None


def expand_config(config, extra_studies):
    """Every point of the config's studies and of ``extra_studies``, each validated once
    (nested mappings are flattened to dotted names first); return the points by id, each
    study's point ids, the default seeds, each study's seeds, each study's point names
    (id -> name), each study's protocols beyond the fitted two and each study's fit options
    (the config's `fit:` with the study's own over it, checked as `biaxial fit` checks them).
    """
    from biaxial.fit.settings import FitSettings

    config["parameters"] = biaxial_params.flatten(config["parameters"] or {})
    taken = sorted(set(config["studies"]) & set(extra_studies))
    if taken:
        raise WorkflowError(
            f"config: study {taken[0]!r}: the name is the accuracy study's own"
        )
    studies = {**config["studies"], **extra_studies}
    try:
        biaxial_params.validate(config["parameters"])
    except ParameterError as exc:
        raise WorkflowError(f"config: parameters: {exc}") from None
    try:
        seeds = biaxial_points.seed_list(config["seeds"])
        study_seeds, study_protocols, study_fit = {}, {}, {}
        for name, study in studies.items():
            try:
                study_seeds[name] = biaxial_points.study_seeds(study, config["seeds"])
                study_protocols[name] = biaxial_points.study_protocols(study)
                study_fit[name] = biaxial_points.study_fit(study)
                FitSettings.from_options({**config.get("fit", {}), **study_fit[name]})
            except ParameterError as exc:
                raise ParameterError(f"study {name!r}: {exc}") from None
        found, members = biaxial_points.expand_studies(config["parameters"], studies)
        biaxial_points.check_workflow_size(
            found, members, study_seeds, config.get("paths", [])
        )
    except ParameterError as exc:
        raise WorkflowError(f"config: {exc}") from None
    names = {
        name: biaxial_points.study_point_names(
            config["parameters"], study, found, members[name]
        )
        for name, study in studies.items()
    }
    return found, members, seeds, study_seeds, names, study_protocols, study_fit


check_config_files(workflow.configfiles)
validate_config(config)
ACCURACY_SETTINGS, ACCURACY_STUDIES = accuracy_studies(config)
POINTS, STUDIES, SEEDS, STUDY_SEEDS, POINT_NAMES, STUDY_PROTOCOLS, STUDY_FIT = (
    expand_config(config, ACCURACY_STUDIES)
)
PROTOCOLS = biaxial_points.PROTOCOLS
# The paths beyond the fitted protocols that the config asks for, in their canonical order.
PATHS = [path for path in PATH_PROTOCOLS if path in config.get("paths", [])]
FIGURES = (
    "fig3_isotropic",
    "fig4_shear",
    "fig5_shear_zoom",
    "fig6_anisotropy",
    "fig7_model",
)
TABLES = ("table1", "table2")

# Seed sets: a label per study (seeds-1-100, or a hash for other lists; -fit-<hash> after it
# for a study with fit options of its own) and the default one (the config's `seeds`).
# Everything from the ensembles on is made per point and seed set, each seed set's fits with
# its fit options.
SEED_SET = {
    study: biaxial_points.seed_set_id(STUDY_SEEDS[study], STUDY_FIT[study])
    for study in STUDIES
}
DEFAULT_SEED_SET = biaxial_points.seed_set_id(SEEDS)
SEED_SETS = {DEFAULT_SEED_SET: SEEDS}
SEED_SETS.update({SEED_SET[study]: STUDY_SEEDS[study] for study in STUDIES})
FIT_OPTIONS = {DEFAULT_SEED_SET: config.get("fit", {})}
FIT_OPTIONS.update(
    {
        SEED_SET[study]: {**config.get("fit", {}), **STUDY_FIT[study]}
        for study in STUDIES
    }
)
ENSEMBLE_SETS = sorted(
    {(p, SEED_SET[study]) for study in STUDIES for p in STUDIES[study]}
)
# A study whose fits pool both shear directions (fit option shear_directions 2) runs the
# mirrored shear of each packing as one of its own protocols.
for study in STUDIES:
    if FIT_OPTIONS[SEED_SET[study]].get("shear_directions", 1) == 2:
        STUDY_PROTOCOLS[study] = [*STUDY_PROTOCOLS[study], MIRRORED_SHEAR]
# The protocols a study runs as its own, beside the fitted two (its `protocols:`, the linear
# response `moduli`, and the mirrored shear above), with the fit option that passes each one's
# ensemble; per protocol the points and seed sets of the studies that run it.
MODULI = biaxial_points.MODULI
OWN_PROTOCOL_OPTIONS = {MODULI: "--moduli", MIRRORED_SHEAR: "--mirrored-shear"}
OWN_PROTOCOL_SETS = {
    protocol: sorted(
        {
            (p, SEED_SET[study])
            for study in STUDIES
            if protocol in STUDY_PROTOCOLS[study]
            for p in STUDIES[study]
        }
    )
    for protocol in OWN_PROTOCOL_OPTIONS
}
# Every protocol an ensemble can be gathered of.
GATHERED_PROTOCOLS = [
    *PROTOCOLS,
    MIRRORED_SHEAR,
    *PATH_PROTOCOLS,
    *biaxial_points.STUDY_PROTOCOLS,
]
# Packings: one per preparation (the parameters a packing depends on) and seed.
PREPARATION = {p: biaxial_points.preparation_id(values) for p, values in POINTS.items()}
PREPARATIONS = {
    PREPARATION[p]: biaxial_params.preparation_parameters(values)
    for p, values in POINTS.items()
}
PREPARATION_POINTS = {
    prep: [p for p in POINTS if PREPARATION[p] == prep] for prep in PREPARATIONS
}
POINT_BY_NAME = {
    study: {name: p for p, name in POINT_NAMES[study].items()} for study in STUDIES
}

# Result paths, relative to the working directory: the layout of biaxial.vocabulary.layout
# under results/ (docs/workflow.md describes it).
RESULTS = "results"
PACKING_PARAMS = f"{RESULTS}/{layout.PACKING_PARAMS}"
PACKING = f"{RESULTS}/{layout.PACKING}"
PARAMS_FILE = f"{RESULTS}/{layout.PARAMS_FILE}"
RUN = f"{RESULTS}/{layout.RUN}"
MODULI_RUN = RUN.replace("{protocol}", MODULI)
ENSEMBLE = f"{RESULTS}/{layout.ENSEMBLE}"
FIT = f"{RESULTS}/{layout.FIT}"
PREDICT = f"{RESULTS}/{layout.PREDICT}"
MANIFEST = f"{RESULTS}/{layout.MANIFEST}"
DATABASE = f"{RESULTS}/{layout.DATABASE}"
WARM = f"{RESULTS}/warmup/shear.nc"  # the warm-up's last output
SWEEP_TABLE = f"{RESULTS}/{layout.SWEEP_TABLE}"
STUDY_INDEX = f"{RESULTS}/{layout.STUDY_INDEX}"
STUDY_POINT = f"{RESULTS}/{layout.STUDY_POINT}"
STUDY_RECORD = f"{RESULTS}/{layout.STUDY_RECORD}"
# The config files that define this workflow's studies (as given on the command line).
CONFIG_SOURCE = ", ".join(str(path) for path in workflow.configfiles) or "--config"


def on_failure(stage, which):
    """Shell suffix: if the command fails, say which stage and which point, packing or seed
    (``which``, with wildcards), the log, and the log's last lines (the `biaxial` one-line
    error), keeping the exit code."""
    return (
        f" || {{{{ rc=$?; echo '{stage} failed for {which} (exit '$rc'); log: {{log}}' >&2;"
        " tail -n 3 {log} >&2; exit $rc; }}"
    )


def threads_in_batches():
    """Inside a SLURM batch (a job group), run its `run:` jobs in threads as a local run does.

    The executor plugin starts a batch's Snakemake process in remote mode without
    --force-use-threads (it passes that only to single jobs), and Snakemake would then start
    each simulation job as another Snakemake process (its start-up and the package's imports
    again, per job). Profiles are not read there, so the local executor of
    such a process is told here; a Snakemake whose executor has no such setting is left as
    it is."""
    from snakemake.executors import local

    post_init = local.Executor.__post_init__

    def threaded(self):
        post_init(self)
        if hasattr(self, "use_threads"):
            self.use_threads = True

    local.Executor.__post_init__ = threaded


if workflow.remote_exec:
    threads_in_batches()


# The warm-up's simulations: a few steps of 32 discs, for the kernels' sake only.
WARMUP_SMALL = ["--set", "n_particles=32", "--set", "n_samples=3"]


def run_biaxial(commands, log, stage, which):
    """Run: each `biaxial` command of ``commands`` (argument lists) in this job's thread of the
    Snakemake process, its output to ``log``; if one fails, raise with the stage, which point,
    packing or seed, the exit code, the log and the log's last lines (docs/workflow.md, "How
    jobs run")."""
    from biaxial.commands.inprocess import run_commands

    run_commands(commands, log, f"{stage} failed for {which}")


def point_values(point):
    """The parameter set of a point of the config (a clear error for an unknown id)."""
    if point not in POINTS:
        raise WorkflowError(
            f"point {point} is in no study of the config (its parameters are unknown)"
        )
    return POINTS[point]


def preparation_values(prep):
    """The preparation parameters of a packing id of the config."""
    if prep not in PREPARATIONS:
        raise WorkflowError(f"packing {prep} belongs to no point of the config")
    return PREPARATIONS[prep]


def seed_set_seeds(seedset):
    """The seeds of a seed set label of the config."""
    if seedset not in SEED_SETS:
        raise WorkflowError(
            f"seed set {seedset} is the seeds of no study of the config"
        )
    return SEED_SETS[seedset]


def packings_of(point, seeds=None):
    """The packing files a point's runs start from (the default seeds unless given)."""
    point_values(point)
    return expand(
        PACKING, prep=PREPARATION[point], seed=SEEDS if seeds is None else seeds
    )


def runs_of(point, protocol, seeds=None):
    """The run files of a point and protocol (the default seeds unless given)."""
    return expand(
        RUN, point=point, protocol=protocol, seed=SEEDS if seeds is None else seeds
    )


def ensembles_of(point, seedset=None):
    """{protocol: ensemble file} of a point for a seed set (the default one unless given)."""
    seedset = DEFAULT_SEED_SET if seedset is None else seedset
    return {
        p: ENSEMBLE.format(point=point, seedset=seedset, protocol=p) for p in PROTOCOLS
    }


def own_ensembles(point, seedset):
    """{protocol: ensemble file} of the protocols that a point and seed set's study runs as
    its own (`OWN_PROTOCOL_SETS`); {} for none."""
    return {
        protocol: ENSEMBLE.format(point=point, seedset=seedset, protocol=protocol)
        for protocol, sets in OWN_PROTOCOL_SETS.items()
        if (point, seedset) in sets
    }


def fit_rule_options(wildcards):
    """The fit job's options: the seed set's fit options (the config's `fit:`, and a study's
    own over it), the moduli ensemble where the point's study runs moduli (its
    linear-response entries) and the mirrored shear ensemble where its fits pool both shear
    directions. From the wildcards alone, so that Snakemake compares them with the last
    run's (as with `failed_attempts_of`).
    """
    seed_set_seeds(wildcards.seedset)
    options = fit_options(FIT_OPTIONS[wildcards.seedset])
    for protocol, path in own_ensembles(wildcards.point, wildcards.seedset).items():
        options += f" {OWN_PROTOCOL_OPTIONS[protocol]} {path}"
    return options


def paths_outputs(point, seedset):
    """The model on the config's paths for a point and seed set (`biaxial paths`): error,
    least-model and Phi tables (CSV, Markdown) and a figure per path (PNG, PDF); none without
    paths."""
    if not PATHS:
        return []
    base = f"results/points/{point}/{seedset}/paths"
    tables = [
        f"{base}/{name}.{ext}"
        for name in ("paths_error", "least_model", "phi_verdict")
        for ext in ("csv", "md")
    ]
    return tables + [
        f"{base}/figures/paths_{p}.{ext}" for p in PATHS for ext in ("png", "pdf")
    ]


def figure_outputs(point, seedset):
    """Figures 3-7 (PNG, PDF) and Tables 1-2 (Markdown, CSV) of a point and seed set."""
    base = f"results/points/{point}/{seedset}"
    return [
        f"{base}/figures/{name}.{ext}" for name in FIGURES for ext in ("png", "pdf")
    ] + [f"{base}/{name}.{ext}" for name in TABLES for ext in ("md", "csv")]


def fit_options(settings):
    """A `fit:` mapping as `biaxial fit` options (changing them reruns the fits)."""
    options = []
    for key, value in sorted(settings.items()):
        values = value if isinstance(value, list) else [value]
        options.append(f"--{key.replace('_', '-')} " + " ".join(str(v) for v in values))
    return " ".join(options)


def study_fits(study):
    """The fit files of a study's points, for the study's seeds, in sweep order."""
    return [FIT.format(point=p, seedset=SEED_SET[study]) for p in STUDIES[study]]


def study_point_target(study, name):
    """Where a study's point name leads, relative to the study's directory."""
    if study not in STUDIES or name not in POINT_BY_NAME[study]:
        raise WorkflowError(f"study {study!r} has no point named {name!r}")
    return f"../../points/{POINT_BY_NAME[study][name]}/{SEED_SET[study]}"


def study_point_fit(study, name):
    """The fit of a named point of a study (made before its link, never a reason to redo it)."""
    study_point_target(study, name)
    return ancient(
        FIT.format(point=POINT_BY_NAME[study][name], seedset=SEED_SET[study])
    )


def study_targets(study):
    """Everything of a study under results/studies/<study>/: tables, index, the record of
    where it comes from, and the named points."""
    links = [
        STUDY_POINT.format(study=study, name=n) for n in POINT_NAMES[study].values()
    ]
    return [
        SWEEP_TABLE.format(study=study),
        STUDY_INDEX.format(study=study),
        STUDY_RECORD.format(study=study),
        *links,
    ]


def study_record(study):
    """Where a study's links come from: the config files, the seed set and the point of
    each name (results/studies/<study>/study.yaml)."""
    return {
        "study": study,
        "config": CONFIG_SOURCE,
        "seed_set": SEED_SET[study],
        "points": {POINT_NAMES[study][p]: p for p in STUDIES[study]},
    }


def check_study_records():
    """Refuse to repoint a study that another config made: where results/studies/<study>/
    holds the record of other config files, this config must give the study the same seed
    set and the same point for every name the two share (it may add names). The same
    config files, edited, may change them: that is a sweep being changed. The accuracy
    block's own studies (acc_*) belong to its report, which another accuracy config replaces
    as a whole."""
    for study in config["studies"]:
        path = Path(STUDY_RECORD.format(study=study))
        if not path.is_file():
            continue
        try:
            made = read_yaml_mapping(
                path, "study record", ("config", "seed_set", "points")
            )
        except InputFileError as exc:
            raise WorkflowError(f"config: study {study!r}: {exc}") from None
        mine = study_record(study)
        if made["config"] == mine["config"]:
            continue
        shared = set(made["points"]) & set(mine["points"])
        if made["seed_set"] == mine["seed_set"] and all(
            made["points"][name] == mine["points"][name] for name in shared
        ):
            continue
        raise WorkflowError(
            f"config: study {study!r}: results/studies/{study} holds the study of "
            f"{made['config']} ({made['seed_set']}); this config ({mine['config']}, "
            f"{mine['seed_set']}) gives it other points or seeds: rename the study in one of "
            f"the two, or remove results/studies/{study} to replace it"
        )


def manifest_content():
    """studies.yaml: protocols, seed sets, the points of each packing and, per study, its
    seed set, named points, and its own protocols and fit options."""
    return {
        "protocols": [*PROTOCOLS, *PATHS],
        "seed_sets": {label: list(seeds) for label, seeds in sorted(SEED_SETS.items())},
        "packings": {prep: PREPARATION_POINTS[prep] for prep in sorted(PREPARATIONS)},
        "studies": {
            study: {
                "seed_set": SEED_SET[study],
                "points": {POINT_NAMES[study][p]: p for p in STUDIES[study]},
                # a study's own protocols, where it has some
                **(
                    {"protocols": STUDY_PROTOCOLS[study]}
                    if STUDY_PROTOCOLS[study]
                    else {}
                ),
                # and its own fit options, where it has some
                **({"fit": STUDY_FIT[study]} if STUDY_FIT[study] else {}),
            }
            for study in STUDIES
        },
    }


def write_yaml(content, path, header=""):
    """A YAML file written atomically, with an optional comment header."""
    import yaml

    from biaxial.files import write_text

    write_text(header + yaml.safe_dump(content, sort_keys=False), path)


check_study_records()


def relative_link(target, path):
    """``path`` made (or replaced) as a relative symbolic link to ``target``, atomically."""
    tmp = f"{path}.tmp-link"
    if os.path.lexists(tmp):
        os.remove(tmp)
    os.symlink(target, tmp)
    os.replace(tmp, path)


def accuracy_plan_config():
    """What the accuracy study's plan is made of (`biaxial accuracy study-plan
    --config-json`): the config's parameters, seeds, fit and accuracy blocks as JSON text, so
    that a change of any of them makes the study plan again."""
    import json

    parts = ("parameters", "seeds", "fit", "accuracy")
    return json.dumps({key: config[key] for key in parts if key in config})


def accuracy_report(wildcards):
    """The target of `snakemake accuracy`: the report, or what to run without the block."""
    if ACCURACY_SETTINGS is None:
        raise WorkflowError(
            "the config has no 'accuracy:' block; run "
            "snakemake accuracy --cores 2 --configfile config/accuracy.yaml"
        )
    return ACCURACY_REPORT


MAX_FAILED = config.get("max_failed_fraction", biaxial_failures.MAX_FAILED_FRACTION)
# Every packing, run, ensemble and fit the config's studies hold ({kind: files}).
DATA_FILES = {
    "packings": sorted(
        {
            path
            for study in STUDIES
            for p in STUDIES[study]
            for path in packings_of(p, STUDY_SEEDS[study])
        }
    ),
    "runs": sorted(
        {
            path
            for study in STUDIES
            for p in STUDIES[study]
            for protocol in [*PROTOCOLS, *PATHS, *STUDY_PROTOCOLS[study]]
            for path in runs_of(p, protocol, STUDY_SEEDS[study])
        }
    ),
    "ensembles": [
        ENSEMBLE.format(point=p, seedset=s, protocol=protocol)
        for p, s in ENSEMBLE_SETS
        for protocol in [*PROTOCOLS, *PATHS]
    ]
    + [path for p, s in ENSEMBLE_SETS for path in own_ensembles(p, s).values()],
    "fits": [FIT.format(point=p, seedset=s) for p, s in ENSEMBLE_SETS],
}


def failed_attempts_of(pattern):
    """A job's parameter: the failed attempts at its output (``pattern`` with the job's
    wildcards). Computed from the wildcards alone, so that Snakemake records it and reruns
    the job when it changes (a parameter computed from ``output`` is not compared)."""
    return lambda wc: biaxial_failures.failed_attempts(
        pattern.format(**dict(wc.items()))
    )


def report_failed_realizations():
    """At the end of a workflow: the packings and runs whose last attempt failed (each left
    out of its point, with its cause), and how to retry them."""
    import sys

    failed = [
        path
        for kind in ("packings", "runs")
        for path in DATA_FILES[kind]
        if biaxial_failures.last_attempt_failed(path)
    ]
    if not failed:
        return
    lines = [
        f"{len(failed)} realization files are failure records (left out of their points):"
    ]
    lines += [
        f"  {path}: {biaxial_failures.last_failure_text(path)}" for path in failed
    ]
    lines.append("Run the same command again to retry exactly these.")
    print("\n".join(lines), file=sys.stderr)


ACCURACY_REPORT = "results/accuracy/REPORT.md"
ACCURACY_TABLE = "results/accuracy/accuracy.csv"
ACCURACY_PLAN = "results/accuracy/study.yaml"
