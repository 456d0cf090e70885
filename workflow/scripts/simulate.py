"""Snakemake script of the `dambreak` and `downstream` rules: one `sph` run."""
import logging
from pathlib import Path

import yaml

from sph.config import validate
from sph.simulation import run_simulation

snakemake = globals()["snakemake"]  # injected by Snakemake (script: directive)
logging.basicConfig(filename=snakemake.log[0], level=logging.INFO,
                    format="%(asctime)s %(name)s %(levelname)s %(message)s")
raw = snakemake.params.run
Path(snakemake.output.runfile).write_text(yaml.safe_dump(raw, sort_keys=False))
cfg = validate(raw, source=snakemake.output.runfile)
rec = run_simulation(cfg, Path(snakemake.output.record).parent, progress="log", resume=True,
                     threads=snakemake.threads,
                     restart_from=snakemake.input.get("state"))
logging.getLogger("sph").info("run %s: %s", raw["name"], rec["status"])
