# SLURM via snakemake-executor-plugin-slurm (pip install -e ".[slurm]"). Use it *instead of*
# the default profile:   snakemake --workflow-profile workflow/profiles/slurm
# Adapt `slurm_partition` and the limits below to your cluster (docs/workflow.md, "SLURM").
executor: slurm
jobs: 50                      # SLURM jobs (batches) in flight at once
cores: 2                      # CPUs of one batch: its jobs are stacked in layers of at most this
                              # many (does not limit the cluster as a whole; `jobs` does)
rerun-incomplete: true
show-failed-logs: true
latency-wait: 30
retries: 1
# The plugin prefers sacct; squeue also works where no accounting database exists.
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 5
default-resources:
  mem_mb: 1000
  runtime: 30                 # minutes
  cpus_per_task: 1
  # slurm_partition: "compute"
set-resources:
  warmup: {runtime: 20, mem_mb: 1500}
  prepare: {runtime: 60, mem_mb: 1000}
  run: {runtime: 60, mem_mb: 1000}
  moduli: {runtime: 20, mem_mb: 1000}
  gather: {runtime: 15, mem_mb: 2000}
  fit: {runtime: 20, mem_mb: 2000}
  predict: {runtime: 20, mem_mb: 2000}
  figures: {runtime: 20, mem_mb: 2000}
  study_tables: {runtime: 10, mem_mb: 1000}
  database: {runtime: 10, mem_mb: 1000}
# A seed's prepare and the runs of every point that starts from that packing form one group
# component; `seeds=2` packs two seeds (6 jobs for one point) into one SLURM job, run `cores`
# at a time inside it, in threads of the batch's one Snakemake process (workflow/rules/common.smk,
# threads_in_batches): 100 seeds -> 50 submissions instead of 300. On bigger nodes raise both numbers, e.g. seeds=8 with cores: 8; a batch
# asking for more CPUs than a node has pends forever.
groups:
  - prepare=seeds
  - run=seeds
  - moduli=seeds
group-components:
  - seeds=2
