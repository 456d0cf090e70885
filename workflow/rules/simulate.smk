# The two segments. A run that goes unstable still completes the job: its run.json says
# `failed` with the guard and time, and the campaign goes on. A killed job resumes from
# its checkpoint when rerun. One dam break per preset (its folder named by its run
# file's hash, common.smk dambreak_dir); every downstream run restarts from its preset's.


def _dambreak_params(wildcards):
    if dambreak_dir(wildcards.res) != f"results/{wildcards.res}/dambreak-{wildcards.key}":
        raise WorkflowError(
            f"results/{wildcards.res}/dambreak-{wildcards.key} is not the dam break of this "
            f"config (that is {dambreak_dir(wildcards.res)}): its run file has changed")
    return dambreak_run(wildcards.res)


rule dambreak:
    output:
        state="results/{res}/dambreak-{key}/state.nc",
        frames="results/{res}/dambreak-{key}/frames.nc",
        record="results/{res}/dambreak-{key}/run.json",
        runfile="results/{res}/dambreak-{key}/run.yaml",
    params:
        run=_dambreak_params,
        # the calibration's verification run (rule calibrate) is this dam break when its
        # run file is this one: adopted, not run again (workflow/scripts/simulate.py)
        adopt="results/{res}/calibration/verify",
    threads: 2
    priority: SIMULATION_PRIORITY
    resources:
        gpu=gpus,
    log:
        "results/logs/{res}/dambreak-{key}.log",
    script:
        "../scripts/simulate.py"


rule downstream:
    input:
        state=lambda wildcards: f"{dambreak_dir(wildcards.res)}/state.nc",
    output:
        state="results/{res}/runs/{run_id}/state.nc",
        frames="results/{res}/runs/{run_id}/frames.nc",
        record="results/{res}/runs/{run_id}/run.json",
        runfile="results/{res}/runs/{run_id}/run.yaml",
    params:
        run=downstream_run,
    threads: DOWNSTREAM_THREADS
    priority: downstream_cost
    resources:
        gpu=gpus,
    log:
        "results/logs/{res}/{run_id}.log",
    script:
        "../scripts/simulate.py"


# The gate calibration of a preset (README "Calibration"; sph/calibrate.py), as a rule:
#   snakemake --cores 2 results/medium/calibration/calibration.json
# runs the trial dam break and the verification from the calibrated gate, and writes the
# preset's row of the calibration table (config calibration; the row of the config's
# numerics override, if it has one), which the dam breaks and
# downstream runs of that preset then use: their run files (and the dam break's hash)
# change with it, so they rerun.
rule calibrate:
    output:
        record="results/{res}/calibration/calibration.json",
        runfile="results/{res}/calibration/dambreak.yaml",
    params:
        run=lambda wildcards: dambreak_run(wildcards.res, trial=True),
        table=CALIBRATION_TABLE,
        numerics=NUMERICS,
        observations=repo_path("config/observations.tsv"),
    threads: 2
    priority: SIMULATION_PRIORITY
    resources:
        gpu=gpus,
    log:
        "results/logs/{res}/calibrate.log",
    script:
        "../scripts/calibrate.py"
