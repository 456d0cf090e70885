# The convergence target (README "Convergence", analysis/convergence.py): the convergence
# plan's runs at each preset of config convergence.presets, each preset with its own dam
# break and calibrated gate (common.smk), reduced to a campaign per preset, then stacked
# into convergence.nc with each number's observed order, Richardson estimate and error,
# the error table the run table quotes, and one report figure per quantity against dp.
#   snakemake --workflow-profile workflow/profiles/default --cores 2 convergence
from analysis.figures.convergence import FIGURE_QUANTITIES as CONV_FIGURES

CONV_IDS = list(CONV_PLAN["run_id"])


rule convergence_campaign:
    input:
        diagnostics=lambda w: [f"results/{w.res}/runs/{r}/diagnostics.nc" for r in CONV_IDS],
        records=lambda w: [f"results/{w.res}/runs/{r}/run.json" for r in CONV_IDS],
    output:
        "results/convergence/{res}/campaign.nc",
    params:
        options=config.get("analysis", {}),
        labels=CONV_IDS,
        resolutions=lambda w: [w.res] * len(CONV_IDS),
    log:
        "results/logs/convergence/campaign_{res}.log",
    script:
        "../scripts/campaign.py"


rule convergence_dataset:
    input:
        campaigns=expand("results/convergence/{res}/campaign.nc", res=CONV_PRESETS),
        dambreaks=lambda w: [f"{dambreak_dir(r)}/run.json" for r in CONV_PRESETS],
    output:
        nc="results/convergence/convergence.nc",
        errors=report(
            "results/convergence/discretisation_errors.tsv",
            caption="../report/convergence/errors.rst",
            category="Convergence",
            labels={"table": "discretisation errors"},
        ),
    params:
        presets=CONV_PRESETS,
    log:
        "results/logs/convergence/convergence.log",
    script:
        "../scripts/convergence.py"


rule convergence_figure:
    input:
        "results/convergence/convergence.nc",
    output:
        report(
            "results/convergence/figures/{quantity}.png",
            caption="../report/convergence/figure.rst",
            category="Convergence",
            labels={"figure": "{quantity}"},
        ),
    wildcard_constraints:
        quantity="|".join(CONV_FIGURES),
    log:
        "results/logs/convergence/figure_{quantity}.log",
    run:
        from analysis.figures.convergence import draw

        draw(wildcards.quantity, input[0], output[0])


rule convergence:
    input:
        "results/convergence/convergence.nc",
        "results/convergence/discretisation_errors.tsv",
        expand("results/convergence/figures/{quantity}.png", quantity=CONV_FIGURES),
