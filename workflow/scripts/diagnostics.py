"""Snakemake script of the `diagnostics` rule: frames.nc -> diagnostics.nc."""
import logging

from analysis.diagnostics import DiagnosticOptions, write_diagnostics

snakemake = globals()["snakemake"]  # injected by Snakemake (script: directive)
logging.basicConfig(filename=snakemake.log[0], level=logging.INFO,
                    format="%(asctime)s %(name)s %(levelname)s %(message)s")
opts = {k: tuple(v) if isinstance(v, list) else v for k, v in snakemake.params.options.items()}
ds = write_diagnostics(snakemake.input.frames, snakemake.output[0], DiagnosticOptions(**opts))
logging.getLogger("analysis").info("%s: %d frames, reach %.4g m", snakemake.output[0],
                                   ds.sizes["time"], float(ds["reach"]))
