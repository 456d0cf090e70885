# Post-processing (analysis package): per-run diagnostics, then the campaign dataset with
# the dimensionless numbers and the regimes (science.md sections 4-5).


rule diagnostics:
    input:
        frames="results/{res}/runs/{run_id}/frames.nc",
        record="results/{res}/runs/{run_id}/run.json",
    output:
        "results/{res}/runs/{run_id}/diagnostics.nc",
    params:
        options=config.get("analysis", {}),
    log:
        "results/logs/{res}/diagnostics_{run_id}.log",
    script:
        "../scripts/diagnostics.py"


rule campaign:
    input:
        diagnostics=expand("results/{{res}}/runs/{run_id}/diagnostics.nc",
                           run_id=PLAN["run_id"]),
        records=expand("results/{{res}}/runs/{run_id}/run.json", run_id=PLAN["run_id"]),
    output:
        "results/{res}/campaign.nc",
    params:
        options=config.get("analysis", {}),
    log:
        "results/logs/{res}/campaign.log",
    script:
        "../scripts/campaign.py"
