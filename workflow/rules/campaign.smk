# Campaign-level products for the report.


rule run_table:
    input:
        # (a function: a preset without a calibrated gate is refused only when this
        # job is wanted, so its calibration target still builds)
        dambreaks=lambda w: [f"{dambreak_dir(res)}/run.json"
                             for res in dict.fromkeys(r for r, _ in RUNS)],
        runs=[f"results/{res}/runs/{rid}/run.json" for res, rid in RUNS],
        campaign=f"results/{RES}/campaign.nc",
        # the discretisation-error table, where there is one: the table is redrawn when
        # it changes
        errors=[str(repo_path(config["discretisation_errors"]))]
        if repo_path(config["discretisation_errors"]).exists() else [],
    output:
        html=report(
            f"results/{RES}/run_table.html",
            caption="../report/run_table.rst",
            category="Campaign",
            labels={"table": "runs", "resolution": RES},
        ),
        tsv=f"results/{RES}/run_table.tsv",
    params:
        labels=campaign_labels(RUNS),
        resolutions=[res for res, _ in RUNS],
    log:
        f"results/logs/{RES}/run_table.log",
    script:
        "../scripts/run_table.py"
