# The campaign: one dam-break segment, reused by one downstream segment per plan row,
# the diagnostics of every run, the campaign dataset with its regimes,
# and a run table for the report (science.md section 3, architecture.md).
#   snakemake --workflow-profile workflow/profiles/default --cores 2
#   snakemake --report results/report.html
configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/campaign.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/sensitivity.smk"
include: "workflow/rules/convergence.smk"


rule all:
    default_target: True
    input:
        [f"results/{res}/runs/{rid}/run.json" for res, rid in RUNS],
        f"results/{RES}/campaign.nc",
        f"results/{RES}/run_table.html",
        [f"results/{RES}/figures/{s.name}.{s.ext}" for s in FIGURES],
        f"results/{RES}/figures/skipped.html",
