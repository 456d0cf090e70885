# The study's figures (science.md section 7) from this campaign's runs, one rule per
# figure, each a report item with its caption; figures the plan cannot draw are listed,
# with the reason, in figures/skipped.html (analysis.figures.catalogue decides).
from analysis.figures import catalogue

FIGURES, SKIPPED_FIGURES = catalogue(PLAN.reset_index(drop=True))


def _figure_inputs(spec):
    # every figure waits for the campaign dataset (even those drawn from frames alone), so
    # that `--forcerun diagnostics` redraws them all after a change to analysis/; a run's
    # files are those of its preset (RUN_DIR: the first preset for the control)
    inputs = {"campaign": f"results/{RES}/campaign.nc"}
    for r in spec.inputs.get("frames", []):
        inputs[f"frames_{r}"] = f"{RUN_DIR[r]}/frames.nc"
    for r in spec.inputs.get("record", []):
        inputs[f"record_{r}"] = f"{RUN_DIR[r]}/run.json"
    return inputs


for _spec in FIGURES:

    rule:
        name:
            f"figure_{_spec.name}"
        input:
            **_figure_inputs(_spec),
        output:
            report(
                f"results/{RES}/figures/{_spec.name}.{_spec.ext}",
                caption=f"../report/figures/{_spec.family}.rst",
                category=_spec.category,
                labels={"figure": _spec.name.replace("_", " "), "resolution": RES},
            ),
        params:
            figure=_spec.name,
            resolution=RES,
            plan=PLAN.reset_index(drop=True).to_dict("records"),
        log:
            f"results/logs/{RES}/figure_{_spec.name}.log",
        script:
            "../scripts/figure.py"


rule figures_skipped:
    output:
        report(
            f"results/{RES}/figures/skipped.html",
            caption="../report/figures/skipped.rst",
            category="Notes",
            labels={"figure": "figures not drawn", "resolution": RES},
        ),
    params:
        skipped=SKIPPED_FIGURES,
    log:
        f"results/logs/{RES}/figures_skipped.log",
    run:
        from analysis.figures.catalogue import skipped_html

        skipped_html(params.skipped, output[0])
