"""Snakemake script of the `run_table` rule."""
from analysis.runs import write_run_table

snakemake = globals()["snakemake"]  # injected by Snakemake (script: directive)
write_run_table(list(snakemake.input.dambreaks), list(snakemake.input.runs),
                snakemake.output.html, snakemake.output.tsv,
                snakemake.input.get("campaign"), labels=snakemake.params.labels,
                resolutions=snakemake.params.resolutions,
                errors=(list(snakemake.input.errors) or [None])[0])
