"""Snakemake script of the `sensitivity_cost_error` and `sensitivity_stability_map` rules:
one chart from sensitivity.nc."""
import logging

from analysis.figures.sensitivity import draw

snakemake = globals()["snakemake"]  # injected by Snakemake (script: directive)
logging.basicConfig(filename=snakemake.log[0], level=logging.INFO,
                    format="%(asctime)s %(name)s %(levelname)s %(message)s")
draw(snakemake.params.figure, snakemake.input[0], snakemake.output[0])
logging.getLogger("analysis").info("wrote %s", snakemake.output[0])
