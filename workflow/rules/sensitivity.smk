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
                 "shifting", "density_diffusion", "time_stepping"]
if SENS_PLAN["run_id"].duplicated().any():
    raise ValueError(f"sensitivity plan {SENS_PLAN_FILE}: duplicate run_id")
SENS_PLAN = SENS_PLAN.set_index("run_id", drop=False)
SENS_FIGURES = ("sensitivity_cost_error", "sensitivity_stability_map")
# a plan row's shifting: on (the default scheme, lind), delta-plus, off
SHIFTING_VALUES = ("on", "delta-plus", "off")
# the exact-solution group: the steady capped-HB film (config/sensitivity/film.yaml)
SENS_FILM_PLAN_FILE = config.get("sensitivity_film_plan", "config/plans/sensitivity_film.tsv")
SENS_FILM_BASE = yaml.safe_load(repo_path("config/sensitivity/film.yaml").read_text())
SENS_FILM_PLAN = pd.read_csv(repo_path(SENS_FILM_PLAN_FILE), sep="\t", comment="#",
                             dtype={"run_id": str})
for _name, _plan in ((SENS_PLAN_FILE, SENS_PLAN), (SENS_FILM_PLAN_FILE, SENS_FILM_PLAN)):
    if list(_plan.columns) != _SENS_COLUMNS:
        raise ValueError(f"sensitivity plan {_name}: columns must be {_SENS_COLUMNS}, "
                         f"got {list(_plan.columns)}")
if set(SENS_FILM_PLAN["run_id"]) & set(SENS_PLAN["run_id"]) or \
        SENS_FILM_PLAN["run_id"].duplicated().any():
    raise ValueError(f"sensitivity plans: run ids must be unique across {SENS_PLAN_FILE} "
                     f"and {SENS_FILM_PLAN_FILE}")
SENS_FILM_PLAN = SENS_FILM_PLAN.set_index("run_id", drop=False)


def _row_run(base, row, name):
    """A run file: ``base`` with the plan row's numerics."""
    run = _copy.deepcopy(base)
    run["name"] = name
    num = run.setdefault("numerics", {})
    c0 = str(row["c0"]).strip()
    num.update(c0=c0 if c0 == "auto" else float(c0), dp=float(row["dp"]),
               h_over_dp=float(row["h_over_dp"]),
               cfl=float(row["cfl"]), viscosity=str(row["viscosity"]),
               density_diffusion=float(row["density_diffusion"]),
               time_stepping=str(row["time_stepping"]))
    shift = str(row["shifting"])
    if shift not in SHIFTING_VALUES:
        raise ValueError(f"sensitivity plan row {name}: shifting {shift!r}; allowed: "
                         f"{', '.join(SHIFTING_VALUES)}")
    num["shifting"] = {**num.get("shifting", {}), "enabled": shift != "off"}
    if shift == "delta-plus":
        num["shifting"]["scheme"] = "delta-plus"
    run["phases"][0]["mu_reg"] = float(row["mu_reg"])
    run.update(backend_key())
    return run


def sensitivity_run(wildcards):
    """The run file of one plan row: the campaign's scene with the row's numerics."""
    return _row_run(SENS_BASE, SENS_PLAN.loc[wildcards.srun],
                    f"sensitivity-{wildcards.srun}")


def sensitivity_film_run(wildcards):
    """The run file of one film row: the film with the row's numerics, 12 dp long."""
    row = SENS_FILM_PLAN.loc[wildcards.frun]
    run = _row_run(SENS_FILM_BASE, row, f"sensitivity-film-{wildcards.frun}")
    run["scene"]["length"] = 12 * float(row["dp"])
    return run


# every row's run file is checked before any job starts (common.smk)
check_run_files(SENS_PLAN_FILE, SENS_PLAN.to_dict("records"),
                lambda row: sensitivity_run(SimpleNamespace(srun=row["run_id"])))
check_run_files(SENS_FILM_PLAN_FILE, SENS_FILM_PLAN.to_dict("records"),
                lambda row: sensitivity_film_run(SimpleNamespace(frun=row["run_id"])))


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


use rule sensitivity_run as sensitivity_film_run with:
    output:
        state="results/sensitivity/film/{frun}/state.nc",
        frames="results/sensitivity/film/{frun}/frames.nc",
        record="results/sensitivity/film/{frun}/run.json",
        runfile="results/sensitivity/film/{frun}/run.yaml",
    wildcard_constraints:
        frun="|".join(SENS_FILM_PLAN["run_id"]),
    params:
        run=sensitivity_film_run,
    log:
        "results/logs/sensitivity/film/{frun}.log",


rule sensitivity_reduce:
    input:
        frames=expand("results/sensitivity/{srun}/frames.nc", srun=SENS_PLAN["run_id"]),
        records=expand("results/sensitivity/{srun}/run.json", srun=SENS_PLAN["run_id"]),
        film_frames=expand("results/sensitivity/film/{frun}/frames.nc",
                           frun=SENS_FILM_PLAN["run_id"]),
        film_records=expand("results/sensitivity/film/{frun}/run.json",
                            frun=SENS_FILM_PLAN["run_id"]),
    output:
        nc="results/sensitivity/sensitivity.nc",
        tsv=report("results/sensitivity/sensitivity.tsv",
                   caption="../report/sensitivity/table.rst", category="Sensitivity",
                   labels={"figure": "sensitivity table"}),
        film_tsv=report("results/sensitivity/sensitivity_film.tsv",
                        caption="../report/sensitivity/film_table.rst",
                        category="Sensitivity", labels={"figure": "film (exact) table"}),
    params:
        plan=SENS_PLAN.reset_index(drop=True).to_dict("records"),
        plan_file=SENS_PLAN_FILE,
        film_plan=SENS_FILM_PLAN.reset_index(drop=True).to_dict("records"),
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
        "results/sensitivity/sensitivity_film.tsv",
        expand("results/sensitivity/figures/{sfig}.png", sfig=SENS_FIGURES),
