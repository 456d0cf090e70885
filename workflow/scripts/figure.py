"""Snakemake script of the `figure_*` rules: one figure from the campaign's files."""
import logging

import pandas as pd

from analysis.figures import catalogue, make

snakemake = globals()["snakemake"]  # injected by Snakemake (script: directive)
logging.basicConfig(filename=snakemake.log[0], level=logging.INFO,
                    format="%(asctime)s %(name)s %(levelname)s %(message)s")
plan = pd.DataFrame(snakemake.params.plan)
(spec,) = [s for s in catalogue(plan)[0] if s.name == snakemake.params.figure]
inp = dict(snakemake.input.items())
try:
    make(spec, snakemake.output[0], campaign=inp.get("campaign"),
         frames={k[len("frames_"):]: v for k, v in inp.items() if k.startswith("frames_")},
         records={k[len("record_"):]: v for k, v in inp.items() if k.startswith("record_")},
         plan=plan, resolution=snakemake.params.resolution)
except Exception:
    logging.getLogger("analysis").exception("figure %s failed", spec.name)
    raise
logging.getLogger("analysis").info("wrote %s", snakemake.output[0])
