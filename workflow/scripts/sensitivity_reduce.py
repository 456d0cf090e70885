"""Snakemake script of `sensitivity_reduce`: the plan's runs -> sensitivity.nc and .tsv."""
import logging
from pathlib import Path

import pandas as pd

from analysis.sensitivity import write_sensitivity

snakemake = globals()["snakemake"]  # injected by Snakemake (script: directive)
logging.basicConfig(filename=snakemake.log[0], level=logging.INFO,
                    format="%(asctime)s %(name)s %(levelname)s %(message)s")
plan = pd.DataFrame(snakemake.params.plan)
dirs = {Path(f).parent.name: Path(f).parent for f in snakemake.input.records}
film_dirs = {Path(f).parent.name: Path(f).parent for f in snakemake.input.film_records}
write_sensitivity(plan, dirs, snakemake.output.nc, snakemake.output.tsv,
                  plan_file=snakemake.params.plan_file,
                  film_plan=pd.DataFrame(snakemake.params.film_plan), film_dirs=film_dirs,
                  film_tsv_path=snakemake.output.film_tsv)
logging.getLogger("analysis").info("wrote %s", snakemake.output.nc)
