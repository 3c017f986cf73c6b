# Local runs: snakemake --workflow-profile workflow/profiles/default
# (plain `snakemake --cores 2` works as well; this adds the settings below).
cores: all
rerun-incomplete: true
keep-going: true          # other seeds go on when one fails; the failure is reported at the end
show-failed-logs: true
latency-wait: 5
# Snakemake's own process re-examines every ready job at each scheduling round. With these two
# settings it picks greedily among 10 ready jobs drawn at random: on the paper's DAG with 50-disc
# packings (311 jobs), Snakemake's own CPU fell from 55 s (default ILP scheduler) to 33 s and the
# wall time to 0.88 times.
scheduler: greedy
scheduler-subsample: 10
default-resources:
  mem_mb: 1000
  runtime: 60
