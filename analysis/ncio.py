"""Writing the analysis datasets: CF provenance attributes and atomic netCDF files."""
from __future__ import annotations

import datetime as _dt
import json
import os
from pathlib import Path

import numpy as np
import xarray as xr

from . import __version__


def code_versions(versions) -> str:
    """The distinct code versions of a product's inputs, in their order, joined by ", "
    (each input may itself name several): a campaign over runs of several commits says
    so, not only its first run's."""
    seen = dict.fromkeys(v.strip() for vs in versions for v in str(vs).split(",")
                         if v.strip())
    return ", ".join(seen)


def provenance(title: str, source_config: dict | None = None, code_version: str = "",
               inputs: list[str] | None = None) -> dict:
    """Global attributes: CF conventions, title, history, the run config and versions."""
    now = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    attrs = {
        "Conventions": "CF-1.10",
        "title": title,
        "source": f"analysis {__version__} on files from sph {code_version}".strip(),
        "history": f"{now} created by analysis {__version__}",
        "date_created": now,
        "analysis_version": __version__,
        "code_version": code_version,
    }
    if source_config is not None:
        attrs["run_config"] = json.dumps(source_config, sort_keys=True)
    if inputs:
        attrs["inputs"] = " ".join(str(p) for p in inputs)
    return attrs


def _encoding(ds: xr.Dataset) -> dict:
    enc = {}
    for name, var in ds.variables.items():
        if name in ds.coords:
            enc[name] = {"_FillValue": None}
        elif np.issubdtype(var.dtype, np.floating) and var.ndim > 0:
            enc[name] = {"zlib": True, "complevel": 4}
    return enc


def write_dataset(ds: xr.Dataset, path: str | Path) -> None:
    """Write ``ds`` to ``path`` via a temporary file renamed into place, so that a reader
    (Snakemake) never sees half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        ds.to_netcdf(tmp, engine="netcdf4", encoding=_encoding(ds))
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
