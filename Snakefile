# biaxial: the paper's DEM study as a workflow.
#
#   snakemake --cores 2                                  # the paper (config/config.yaml)
#   snakemake --cores 2 --configfile config/smoke.yaml   # the same DAG in about a minute
#   snakemake --workflow-profile workflow/profiles/slurm # on a SLURM cluster
#   snakemake --report results/report.html               # figures and tables, with captions
#
# DAG: prepare(packing, seed) -> run(point, protocol, seed) (and moduli(point, seed) for a
# study with `protocols: [moduli]`, mirrored_shear for one with `fit: {shear_directions: 2}`) -> gather(point, seed set, protocol) -> fit -> predict -> figures (and, with `paths:`, the model on those paths); per study its tables, index and named points; one
# database over all. Every job calls the `biaxial` command; the config is validated (and every
# study point expanded and checked) before any job starts. Layout: docs/workflow.md.

from snakemake.utils import min_version

min_version("8.0")


# The paper by default; a --configfile on the command line replaces it (instead of being merged
# into it, which would add the paper's study to every other config).
if not workflow.overwrite_configfiles:

    configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"


wildcard_constraints:
    point="[0-9a-f]{12}",
    prep="[0-9a-f]{12}",
    seed=r"\d+",
    protocol="|".join([*PROTOCOLS, MIRRORED_SHEAR, *PATH_PROTOCOLS]),
    seedset=r"seeds-(\d+-\d+|[0-9a-f]{8})(-fit-[0-9a-f]{8})?",
    study="[A-Za-z][A-Za-z0-9_-]*",
    name=rf"{biaxial_points.BASE_NAME}|[^/]+=[^/]+|[0-9a-f]{{12}}",


localrules:
    all,
    point_params,
    packing_params,
    manifest,
    study_point,
    study_record,
    accuracy,
    accuracy_study_plan,


include: "workflow/rules/params.smk"
include: "workflow/rules/prepare.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/moduli.smk"
include: "workflow/rules/gather.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/predict.smk"
include: "workflow/rules/paths.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/studies.smk"
include: "workflow/rules/database.smk"
include: "workflow/rules/accuracy.smk"


rule all:
    input:
        DATABASE,
        # every packing, run, ensemble and fit by name: one removed after a failure is made
        # again, even where the files made from it are still there
        unpack(lambda wc: DATA_FILES),
        [figure_outputs(p, s) for p, s in ENSEMBLE_SETS],
        [paths_outputs(p, s) for p, s in ENSEMBLE_SETS],
        [study_targets(study) for study in STUDIES],


onstart:
    # Snakemake's job-rate limiter makes its own thread busy in a local run (docs/workflow.md)
    from biaxial.commands.inprocess import unthrottle_local_scheduler

    unthrottle_local_scheduler(workflow)


onsuccess:
    report_failed_realizations()


onerror:
    report_failed_realizations()
