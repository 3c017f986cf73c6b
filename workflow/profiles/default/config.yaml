# Local runs: snakemake --workflow-profile workflow/profiles/default
# (plain `snakemake --cores 2` works as well; this adds the settings below).
cores: all
rerun-incomplete: true
keep-going: true          # other seeds go on when one fails; the failure is reported at the end
show-failed-logs: true
latency-wait: 5
default-resources:
  mem_mb: 1000
  runtime: 60
