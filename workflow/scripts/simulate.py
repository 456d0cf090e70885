"""Snakemake script of the simulation rules (`dambreak`, `downstream`, `sensitivity_run`,
`sensitivity_film_run`): one `sph` run. A refused run file, restart state or backend
fails the job with the reason in its log (no traceback); a failed run completes it.
A rule's ``adopt`` folder holding a completed run of the same run file by the same solver
(the dam break's: its preset's calibration verification) is taken as the job's run
instead of running it again (`sph.io.adopt_run`)."""
import logging
import sys
from pathlib import Path

import yaml

from sph.config import ConfigError, validate
from sph.cuda import BackendUnavailable
from sph.io import adopt_run, finished_run
from sph.restart import RestartError
from sph.simulation import ResumeError, run_simulation
from sph.soundspeed import SoundSpeedError

snakemake = globals()["snakemake"]  # injected by Snakemake (script: directive)
logging.basicConfig(filename=snakemake.log[0], level=logging.INFO,
                    format="%(asctime)s %(name)s %(levelname)s %(message)s")
log = logging.getLogger("sph")
raw = snakemake.params.run
Path(snakemake.output.runfile).write_text(yaml.safe_dump(raw, sort_keys=False))
try:
    cfg = validate(raw, source=snakemake.output.runfile)
    outdir = Path(snakemake.output.record).parent
    adopt = snakemake.params.get("adopt")
    done = finished_run(adopt, cfg) if adopt else None
    if done is not None:
        rec = adopt_run(adopt, outdir, done)
        log.info("run %s: the completed run of this run file in %s adopted (not run "
                 "again)", raw["name"], adopt)
    else:
        rec = run_simulation(cfg, outdir, progress="log", resume=True,
                             threads=snakemake.threads,
                             restart_from=snakemake.input.get("state"))
except (ConfigError, ResumeError, RestartError, SoundSpeedError, BackendUnavailable) as exc:
    log.error("run %s refused: %s", raw.get("name"), exc)
    print(f"sph run {raw.get('name')}: {exc} (log: {snakemake.log[0]})", file=sys.stderr)
    sys.exit(2)
log.info("run %s: %s", raw["name"], rec["status"])
