# Local runs. A plain `snakemake --cores 2` reads this profile: Snakemake loads
# profiles/default beside the Snakefile on its own, and the top-level `profiles` links to
# workflow/profiles. `--workflow-profile none` leaves it out.
cores: all
rerun-incomplete: true
keep-going: true          # other seeds go on when one fails; the failure is reported at the end
show-failed-logs: true
latency-wait: 5
# The simulation rules (warmup, prepare, run) are `run:` rules: in threads of this Snakemake
# process, which has imported the package and loaded the numba kernels once, instead of one
# new `biaxial` process per job (docs/workflow.md, "How jobs run").
force-use-threads: true
# Snakemake's own process re-examines every ready job at each scheduling round, and its default
# ILP scheduler starts a solver process for it. With these two settings it picks greedily among
# 10 ready jobs drawn at random, at a fraction of the CPU (docs/performance.md, "Snakemake's
# scheduler").
scheduler: greedy
scheduler-subsample: 10
default-resources:
  mem_mb: 1000
  runtime: 60
