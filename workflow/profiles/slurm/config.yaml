# Workflow profile for a SLURM cluster (README, "Cluster (SLURM)"): every job is an
# sbatch job; Snakemake itself runs on the login node and waits for them.
#   pip install -e '.[cluster]'        # snakemake-executor-plugin-slurm
#   snakemake --workflow-profile workflow/profiles/slurm --config resolution=coarse
# Docs: https://snakemake.github.io/snakemake-plugin-catalog/plugins/executor/slurm.html
# Anything here can be overridden on the command line (e.g. --jobs 20,
# --set-resources downstream:runtime=600, --slurm-status-command squeue).
executor: slurm
# at most this many jobs queued or running at once
jobs: 100
# shared file systems can show a job's outputs late on the login node
latency-wait: 60
# a failed job (e.g. killed at its time limit, SLURM state TIMEOUT) is submitted again,
# with attempt = 2, 3 (the runtimes below grow with it); the simulation resumes from the
# checkpoint the killed attempt left (sph checkpoints every time.checkpoint_interval
# wall seconds, 600 s by default), and nothing the killed attempt half-wrote is taken
# as a result (outputs are written under temporary names and renamed when complete)
retries: 2
rerun-incomplete: true
# go on with the other runs when one job fails (a run that merely goes unstable does
# not fail its job: it is recorded in its run.json)
keep-going: true
printshellcmds: true
show-failed-logs: true

# Resources: cpus_per_task (sbatch --cpus-per-task), mem_mb (--mem, per job, MB),
# runtime (-t, minutes), and the site's slurm_partition (-p) / slurm_account (-A).
# Strings are Python expressions Snakemake evaluates per job, with `attempt` (1 for the
# first try) and `wildcards` (the simulation rules dambreak, downstream and calibrate
# have `wildcards.res`, the resolution preset each job runs at, so with resolution: auto
# every job gets its own preset's time limit).
#
# Costs, measured on a 2-core workstation (README "Costs" and "Time stepping",
# dual time stepping, the presets' delta-plus + consistent + spread shifting, 2026-12-22):
# preset `coarse` (dp = 4 mm, about 5 000 particles): the dam break 2.1-2.6 min with 2
# threads; a 10 s downstream segment 3.8-5.9 min on 1 thread (five of the main job's seven;
# the other two took 12 and 18 min with the same step counts: a loaded host);
# `medium` (dp = 2 mm, 16 000 particles): the dam break 14.3 min with 2 threads, the
# control's 10 s 27 min and the beds' 33-42 min on 1 thread (the convergence target);
# `fine` (dp = 1 mm, 58 000 particles in the dam break; resolution: auto's preset for 3-5
# mm beds), measured 2026-12-24 with 2 threads: the dam break 58-106 min, a 10 s segment
# 54 min (the control), 91 min (the 30 mm bed) and about 95 min (the 12 mm bed);
# `paper` (dp = 0.5 mm, h/dp = 2.8, about 200 000 particles) far more (a GPU job; not
# measured on CPUs). `smoke` (CI): the dam break 1-2 min, a 0.05 s downstream segment
# seconds. The runtimes requested are these times x 3 (slower cores, busy nodes), per
# preset, times the attempt:
# runtime must be scaled by preset. Memory: a smoke simulation process stayed at about
# 0.2 GB resident (ps; not measured at the larger presets); mem_mb leaves room.
# GPUs (backend cuda, README "GPU backend"): with --config backend=cuda the simulation
# rules (dambreak, downstream, sensitivity_run) declare the resource gpu=1 themselves
# (workflow/rules/common.smk, gpus()), which the plugin submits as sbatch --gpus=1; with
# the default backend (cpu) they declare gpu=0 and request none. Per site, e.g.:
#   --set-resources downstream:slurm_partition=gpu dambreak:slurm_partition=gpu
#   --set-resources downstream:gpu_model=a100          # sbatch --gpus=a100:1
#   --set-resources downstream:gpu=0 downstream:gres=gpu:1   # --gres instead of --gpus
#     (the plugin refuses gpu and gres together)
# A GPU job needs few CPU cores (the host only orchestrates): cpus_per_task 2 is enough.
default-resources:
  # diagnostics, campaign, run_table, the figure_* rules, figures_skipped: 1-5 s each at
  # smoke (measured); they read frames.nc, which grows with the preset
  cpus_per_task: 1
  mem_mb: 4000
  runtime: "30 * attempt"
  # slurm_partition: "compute"     # the site's partition (else the cluster's default)
  # slurm_account: "my_project"    # the account to charge (else the plugin guesses)
set-threads:
  # numba threads; the Snakefile's own choice for downstream (cores / runs) assumes one
  # machine, so it is fixed here
  dambreak: 2
  calibrate: 2
  downstream: 2
set-resources:
  dambreak:
    cpus_per_task: 2
    mem_mb: 4000
    # smoke/coarse 10 min (measured 1-3 min); medium 60 (14.3); fine 360 (58-106);
    # paper 2880 (measure first)
    runtime: "{'smoke': 10, 'coarse': 10, 'medium': 60, 'fine': 360}.get(wildcards.res, 2880) * attempt"
  calibrate:
    cpus_per_task: 2
    mem_mb: 4000
    # a trial and a verification dam break: twice the dam break's
    runtime: "2 * {'smoke': 10, 'coarse': 10, 'medium': 60, 'fine': 360}.get(wildcards.res, 2880) * attempt"
  downstream:
    cpus_per_task: 2
    mem_mb: 4000
    # slurm_partition: "gpu"         # the site's GPU partition, for backend=cuda
    # smoke: 10 min; coarse: 20 (measured 3.8-5.9); medium: 150 (27-42); fine: 360
    # (54-95 min with 2 threads); paper: 2880 (2 days, a common partition limit; a run
    # that needs longer goes on from its checkpoint on each retry)
    runtime: "{'smoke': 10, 'coarse': 20, 'medium': 150, 'fine': 360}.get(wildcards.res, 2880) * attempt"
  diagnostics:
    cpus_per_task: 1
    mem_mb: 4000
    runtime: "(30 if wildcards.res in ('smoke', 'coarse') else 120) * attempt"
  convergence_campaign:
    cpus_per_task: 1
    mem_mb: 4000
    runtime: "30 * attempt"
  campaign:
    cpus_per_task: 1
    mem_mb: 4000
    runtime: "30 * attempt"
  run_table:
    cpus_per_task: 1
    mem_mb: 2000
    runtime: "15 * attempt"
