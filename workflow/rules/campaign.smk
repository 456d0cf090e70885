# Campaign-level products for the report.


rule run_table:
    input:
        dambreak=f"{DAMBREAK}/run.json",
        runs=expand("results/{{res}}/runs/{run_id}/run.json", run_id=PLAN["run_id"]),
        campaign="results/{res}/campaign.nc",
    output:
        html=report(
            "results/{res}/run_table.html",
            caption="../report/run_table.rst",
            category="Campaign",
            labels={"table": "runs", "resolution": "{res}"},
        ),
        tsv="results/{res}/run_table.tsv",
    log:
        "results/logs/{res}/run_table.log",
    script:
        "../scripts/run_table.py"
