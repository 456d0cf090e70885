# Workflow profile for a SLURM cluster (needs snakemake-executor-plugin-slurm):
#   snakemake --workflow-profile workflow/profiles/slurm
# (docs: https://snakemake.github.io/snakemake-plugin-catalog/plugins/executor/slurm.html)
executor: slurm
jobs: 100
keep-going: true
rerun-incomplete: true
latency-wait: 60
# per-job totals; runtime in minutes. Adjust slurm_partition / slurm_account to the site.
default-resources:
  mem_mb: 4000
  runtime: 240
set-threads:
  dambreak: 4
  downstream: 4
set-resources:
  dambreak: {runtime: 600, mem_mb: 8000}
  downstream: {runtime: 1440, mem_mb: 8000}
