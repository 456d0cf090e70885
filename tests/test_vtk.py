"""`sph export-vtk`: a run's frames as a ParaView series."""
import re
import subprocess
import sys

import netCDF4

from sph.config import validate
from sph.simulation import run_simulation

from ._tiny import tiny


def test_export_vtk_writes_one_vtu_per_frame_and_a_pvd(tmp_path):
    out = tmp_path / "run"
    run_simulation(validate(tiny(t_end=0.02, output_interval=0.01)), out, progress="none")
    r = subprocess.run([sys.executable, "-m", "sph", "export-vtk", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with netCDF4.Dataset(out / "frames.nc") as ds:
        n_frames, n_particles = ds.dimensions["time"].size, ds.dimensions["particle"].size
    pvd = (out / "vtk" / "frames.pvd").read_text()
    files = re.findall(r'file="([^"]+)"', pvd)
    assert len(files) == n_frames == 3
    head = (out / "vtk" / files[-1]).read_bytes()[:2000].decode("latin-1")
    assert "UnstructuredGrid" in head
    assert f'NumberOfPoints="{n_particles}"' in head
    for name in ("u", "tau_zz", "yield_ratio", "phase"):
        assert f'Name="{name}"' in head
    # no frames: a clear error, exit code 2
    r = subprocess.run([sys.executable, "-m", "sph", "export-vtk", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "frames.nc" in r.stderr
