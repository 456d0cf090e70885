"""`sph export-vtk OUTDIR`: the frames of a run as a ParaView time series.

Writes ``OUTDIR/vtk/frame_NNNNN.vtu`` (unstructured points, one per live particle, with
every frame variable, the particle id and its phase as point data; 2D positions in the
channel frame with y = 0) and ``OUTDIR/vtk/frames.pvd``, the collection ParaView opens
as one animated data set (its time is the simulation time). Uses `pyevtk`. Particles
that have left through the outflow (NaN in ``frames.nc``) are left out of each frame.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr


def export_vtk(outdir: str | Path) -> Path:
    """Write the series for ``outdir/frames.nc``; returns the ``.pvd`` path."""
    from pyevtk.hl import pointsToVTK
    from pyevtk.vtk import VtkGroup

    outdir = Path(outdir)
    src = outdir / "frames.nc"
    if not src.exists():
        raise FileNotFoundError(f"{src} not found (is {outdir} the output of `sph run`?)")
    dest = outdir / "vtk"
    dest.mkdir(exist_ok=True)
    group = VtkGroup(str(dest / "frames"))
    with xr.open_dataset(src) as ds:
        names = [v for v in ds.data_vars if ds[v].dims == ("time", "particle")]
        pid = ds["particle"].values.astype(np.int32)
        phase = ds["phase"].values.astype(np.int32)
        for k in range(ds.sizes["time"]):
            fr = {v: ds[v].values[k].astype(np.float64) for v in names}
            live = np.isfinite(fr["x"])
            x = np.ascontiguousarray(fr["x"][live])
            z = np.ascontiguousarray(fr["z"][live])
            data = {v: np.ascontiguousarray(fr[v][live]) for v in names if v not in ("x", "z")}
            data["velocity_magnitude"] = np.hypot(data["u"], data["w"])
            data["particle"] = np.ascontiguousarray(pid[live])
            data["phase"] = np.ascontiguousarray(phase[live])
            base = dest / f"frame_{k:05d}"
            pointsToVTK(str(base), x, np.zeros_like(x), z, data=data)
            group.addFile(filepath=f"{base}.vtu", sim_time=float(ds["time"].values[k]))
    group.save()
    return dest / "frames.pvd"
