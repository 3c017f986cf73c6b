# biaxial: the paper's DEM study as a workflow.
#
#   snakemake --cores 2                               # the paper (config/config.yaml)
#   snakemake --cores 2 --configfile config/smoke.yaml   # the same DAG in about a minute
#   snakemake --workflow-profile workflow/profiles/slurm # on a SLURM cluster
#
# DAG per study point: prepare(seed) -> run(seed, protocol) -> gather(protocol) -> fit ->
# predict -> figures; then one database over all points. Every job calls the `biaxial`
# command; the config is validated (and every study point expanded and checked) before any
# job starts.

from snakemake.utils import min_version, validate

min_version("8.0")


# The paper by default; a --configfile on the command line replaces it (instead of being merged
# into it, which would add the paper's study to every other config).
if not workflow.overwrite_configfiles:

    configfile: "config/config.yaml"



validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/prepare.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/gather.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/predict.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/database.smk"


rule all:
    input:
        DATABASE,
        [figure_outputs(point) for point in POINTS],
        expand(SWEEP_TABLE, study=STUDIES),


include: "workflow/rules/accuracy.smk"
