"""Snakemake script of the `calibrate` rule: `sph calibrate` of the preset's dam-break run
file, its gate recorded as the preset's row of the calibration table (for the config's
numerics override, if any)."""
import logging
import sys
from pathlib import Path

import yaml

from sph.calibrate import CalibrationError, calibrate, record_calibration
from sph.config import ConfigError, validate

snakemake = globals()["snakemake"]  # injected by Snakemake (script: directive)
logging.basicConfig(filename=snakemake.log[0], level=logging.INFO,
                    format="%(asctime)s %(name)s %(levelname)s %(message)s")
log = logging.getLogger("sph")
raw = snakemake.params.run
out = Path(snakemake.output.record).parent
out.mkdir(parents=True, exist_ok=True)
Path(snakemake.output.runfile).write_text(yaml.safe_dump(raw, sort_keys=False))
try:
    cfg = validate(raw, source=snakemake.output.runfile)
    # resume: a killed job (a cluster time limit) goes on from its runs' checkpoints
    rec = calibrate(cfg, out, snakemake.params.observations, threads=snakemake.threads,
                    progress="log", resume=True)
    record_calibration(snakemake.params.table, snakemake.wildcards.res, rec,
                       numerics=snakemake.params.numerics)
except (ConfigError, CalibrationError) as exc:
    log.error("calibration of %s refused or failed: %s", snakemake.wildcards.res, exc)
    print(f"sph calibrate {snakemake.wildcards.res}: {exc} (log: {snakemake.log[0]})",
          file=sys.stderr)
    sys.exit(2)
log.info("preset %s (numerics override %s): x_gate = %.6g m (verified arrival %s s); "
         "row written to %s", snakemake.wildcards.res, snakemake.params.numerics or "none",
         rec["x_gate"], rec.get("verified_arrival_s"), snakemake.params.table)
