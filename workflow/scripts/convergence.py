"""Snakemake script of the `convergence_dataset` rule: the presets' campaigns ->
convergence.nc and the discretisation-error table."""
import json
import logging
from pathlib import Path

from analysis.convergence import write_convergence

snakemake = globals()["snakemake"]  # injected by Snakemake (script: directive)
logging.basicConfig(filename=snakemake.log[0], level=logging.INFO,
                    format="%(asctime)s %(name)s %(levelname)s %(message)s")
presets = list(snakemake.params.presets)
arrivals = {}
for res, rec in zip(presets, snakemake.input.dambreaks, strict=True):
    t = json.loads(Path(rec).read_text()).get("event_time")
    arrivals[res] = float("nan") if t is None else float(t)
ds = write_convergence(dict(zip(presets, snakemake.input.campaigns, strict=True)),
                       snakemake.output.nc, snakemake.output.errors, arrivals)
logging.getLogger("analysis").info("%s: %d runs at %s", snakemake.output.nc,
                                   ds.sizes["run"], ", ".join(presets))
