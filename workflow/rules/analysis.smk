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


def campaign_labels(runs):
    """The campaign's name of each run: its run id, and ``control_<preset>`` for the
    controls at the presets after the first (one per preset, common.smk campaign_runs)."""
    seen, labels = set(), []
    for res, rid in runs:
        labels.append(rid if rid not in seen else f"{rid}_{res}")
        seen.add(rid)
    return labels


rule campaign:
    input:
        diagnostics=[f"results/{res}/runs/{rid}/diagnostics.nc" for res, rid in RUNS],
        records=[f"results/{res}/runs/{rid}/run.json" for res, rid in RUNS],
    output:
        f"results/{RES}/campaign.nc",
    params:
        options=config.get("analysis", {}),
        labels=campaign_labels(RUNS),
        resolutions=[res for res, _ in RUNS],
    log:
        f"results/logs/{RES}/campaign.log",
    script:
        "../scripts/campaign.py"
