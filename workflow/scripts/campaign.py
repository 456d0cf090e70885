"""Snakemake script of the `campaign` rule: every run's diagnostics -> campaign.nc."""
import logging
from pathlib import Path

from analysis.campaign import RunFiles, write_campaign

snakemake = globals()["snakemake"]  # injected by Snakemake (script: directive)
logging.basicConfig(filename=snakemake.log[0], level=logging.INFO,
                    format="%(asctime)s %(name)s %(levelname)s %(message)s")
runs = [RunFiles(label, Path(d), Path(r), res) for label, res, d, r in zip(
    snakemake.params.labels, snakemake.params.resolutions, snakemake.input.diagnostics,
    snakemake.input.records, strict=True)]
ds = write_campaign(runs, snakemake.output[0],
                    reach_time=snakemake.params.options.get("reach_time", 10.0))
log = logging.getLogger("analysis")
log.info("%s: %d runs, control %s", snakemake.output[0], ds.sizes["run"],
         ds.attrs["control"])
if "warning" in ds.attrs:
    log.warning(ds.attrs["warning"])
