# The sensitivity campaign (science.md section 6, README "Sensitivity campaign (speed
# against accuracy)"): one `sph run` of config/sensitivity/base.yaml per plan row with the
# row's numerics, then the cost / error / stability table and the two charts.
#   snakemake --workflow-profile workflow/profiles/default --cores 2 sensitivity
#   ... sensitivity --config sensitivity_plan=config/plans/sensitivity_full.tsv
# (the full grid). Wiring only: every number is computed in analysis/sensitivity.py.
import copy as _copy

SENS_PLAN_FILE = config.get("sensitivity_plan", "config/plans/sensitivity.tsv")
SENS_BASE = yaml.safe_load(repo_path(config.get("sensitivity_base",
                                                "config/sensitivity/base.yaml")).read_text())
SENS_PLAN = pd.read_csv(repo_path(SENS_PLAN_FILE), sep="\t", comment="#",
                        dtype={"run_id": str})
_SENS_COLUMNS = ["run_id", "c0", "mu_reg", "dp", "h_over_dp", "cfl", "viscosity",
                 "shifting", "density_diffusion"]
if list(SENS_PLAN.columns) != _SENS_COLUMNS:
    raise ValueError(f"sensitivity plan {SENS_PLAN_FILE}: columns must be {_SENS_COLUMNS}, "
                     f"got {list(SENS_PLAN.columns)}")
if SENS_PLAN["run_id"].duplicated().any():
    raise ValueError(f"sensitivity plan {SENS_PLAN_FILE}: duplicate run_id")
SENS_PLAN = SENS_PLAN.set_index("run_id", drop=False)
SENS_FIGURES = ("sensitivity_cost_error", "sensitivity_stability_map")


def sensitivity_run(wildcards):
    """The run file of one plan row: the base scene with the row's numerics."""
    row = SENS_PLAN.loc[wildcards.srun]
    run = _copy.deepcopy(SENS_BASE)
    run["name"] = f"sensitivity-{wildcards.srun}"
    num = run.setdefault("numerics", {})
    num.update(c0=float(row["c0"]), dp=float(row["dp"]), h_over_dp=float(row["h_over_dp"]),
               cfl=float(row["cfl"]), viscosity=str(row["viscosity"]),
               density_diffusion=float(row["density_diffusion"]))
    num["shifting"] = {**num.get("shifting", {}), "enabled": str(row["shifting"]) == "on"}
    run["phases"][0]["mu_reg"] = float(row["mu_reg"])
    run.update(backend_key())
    return run


rule sensitivity_run:
    output:
        state="results/sensitivity/{srun}/state.nc",
        frames="results/sensitivity/{srun}/frames.nc",
        record="results/sensitivity/{srun}/run.json",
        runfile="results/sensitivity/{srun}/run.yaml",
    wildcard_constraints:
        srun="|".join(SENS_PLAN["run_id"]),
    params:
        run=sensitivity_run,
    # one thread per run, jobs side by side (README "Threads": 1.2 x better than two
    # threads one after the other)
    threads: 1
    resources:
        runtime=120,
        gpu=gpus,
    log:
        "results/logs/sensitivity/{srun}.log",
    script:
        "../scripts/simulate.py"


rule sensitivity_reduce:
    input:
        frames=expand("results/sensitivity/{srun}/frames.nc", srun=SENS_PLAN["run_id"]),
        records=expand("results/sensitivity/{srun}/run.json", srun=SENS_PLAN["run_id"]),
    output:
        nc="results/sensitivity/sensitivity.nc",
        tsv=report("results/sensitivity/sensitivity.tsv",
                   caption="../report/sensitivity/table.rst", category="Sensitivity",
                   labels={"figure": "sensitivity table"}),
    params:
        plan=SENS_PLAN.reset_index(drop=True).to_dict("records"),
        plan_file=SENS_PLAN_FILE,
    log:
        "results/logs/sensitivity/reduce.log",
    script:
        "../scripts/sensitivity_reduce.py"


for _sfig in SENS_FIGURES:

    rule:
        name:
            _sfig
        input:
            "results/sensitivity/sensitivity.nc",
        output:
            report(f"results/sensitivity/figures/{_sfig}.png",
                   caption=f"../report/sensitivity/{_sfig}.rst", category="Sensitivity",
                   labels={"figure": _sfig.replace("_", " ")}),
        params:
            figure=_sfig,
        log:
            f"results/logs/sensitivity/{_sfig}.log",
        script:
            "../scripts/sensitivity_figure.py"


rule sensitivity:
    input:
        "results/sensitivity/sensitivity.nc",
        "results/sensitivity/sensitivity.tsv",
        expand("results/sensitivity/figures/{sfig}.png", sfig=SENS_FIGURES),
