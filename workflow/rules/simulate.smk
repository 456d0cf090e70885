# The two segments. A run that goes unstable still completes the job: its run.json says
# `failed` with the guard and time, and the campaign goes on. A killed job resumes from
# its checkpoint when rerun.


rule dambreak:
    output:
        state=f"{DAMBREAK}/state.nc",
        frames=f"{DAMBREAK}/frames.nc",
        record=f"{DAMBREAK}/run.json",
        runfile=f"{DAMBREAK}/run.yaml",
    params:
        run=dambreak_run,
    threads: 2
    resources:
        runtime=60,
        gpu=gpus,
    log:
        f"results/logs/{RES}/dambreak.log",
    script:
        "../scripts/simulate.py"


rule downstream:
    input:
        state=f"{DAMBREAK}/state.nc",
    output:
        state="results/{res}/runs/{run_id}/state.nc",
        frames="results/{res}/runs/{run_id}/frames.nc",
        record="results/{res}/runs/{run_id}/run.json",
        runfile="results/{res}/runs/{run_id}/run.yaml",
    params:
        run=downstream_run,
    threads: DOWNSTREAM_THREADS
    resources:
        runtime=240,
        gpu=gpus,
    log:
        "results/logs/{res}/{run_id}.log",
    script:
        "../scripts/simulate.py"
