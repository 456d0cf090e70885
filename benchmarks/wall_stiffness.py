"""How firmly the floor holds the first fluid row: the static wall-normal force on one
particle moved along the floor's normal, everything else held.

A research measurement (issue 17 item 2, README *Tensile clumping*, At the study's kernel
size), not part of the package. The chosen particle is moved by each offset along ``z``
(the floor is ``z = 0``); with every velocity set to zero the solver's own passes
(`sph.integrate.Stepper`: the walls' extrapolated pressure, then the force pass:
pressure, gravity) give its acceleration ``a_z`` there, its density held. Printed:
``a_z`` per offset [m/s2], the stiffness ``-d a_z / d z`` per 0.1 dp (a least-squares
line over the offsets) and where that line crosses zero (the particle's static
equilibrium height, in dp above the floor surface). Two sources:

* ``state``: particles of a saved ``state.nc`` in an ``x`` window whose height above
  the floor surface lies in a band (the flume: gravity's normal component 9.2 m/s2);
* ``lattice``: the first row of a fresh hydrostatic layer (`sph.scenes` ``layer``, 48 mm
  deep at dp 8 mm, flat floor, c0 8 m/s, the flume's material) per ``h/dp``.

Usage (from the repository root)::

    python benchmarks/wall_stiffness.py state results/xcoarse/runs/control/state.nc \
        --x -1.4 -1.15 --band 0.2 0.6
    python benchmarks/wall_stiffness.py lattice --h-over-dp 1.0 1.3 2.0 2.8
"""
from __future__ import annotations

import argparse
import json
import math

import numba
import numpy as np

from sph.config import Run
from sph.integrate import Stepper
from sph.io import read_state
from sph.options import Numerics
from sph.particles import KIND_FLUID, Phase, PhaseTable
from sph.scenes import build_scene

OFFSETS = (-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3)


def stepper_at_rest(path: str) -> tuple[Stepper, float]:
    """A stepper on the saved state with every velocity zero; returns it and dp."""
    pa, t, steps, attrs = read_state(path)
    cfg = json.loads(attrs["run_config"])
    cfg["numerics"]["c0"] = float(attrs["c0"])
    run = Run.from_config(cfg)
    domain = build_scene(cfg["scene"], run.phases, run.numerics).domain
    pa.u[:] = 0.0
    pa.w[:] = 0.0
    st = Stepper(pa, run.phases, run.numerics, domain, t=t, steps=steps)
    return st, run.numerics.dp


def normal_accel(st: Stepper, pid: int, z: float) -> float:
    """``a_z`` of particle ``pid`` placed at height ``z`` (velocities zero). The rebuilt
    list re-sorts the slots: look particles up by id afterwards."""
    pa = st.pa
    slot = int(np.flatnonzero(pa.pid == pid)[0])
    z_old = pa.z[slot]
    pa.z[slot] = z
    st._force_rebuild = True
    st._neighbours()
    st._gradient(st.fluid_rows)
    st._forces(False, False)
    slot = int(np.flatnonzero(pa.pid == pid)[0])
    a = float(pa.az[slot])
    pa.z[slot] = z_old
    return a


def stepper_lattice(h_over_dp: float, dp: float = 0.008) -> Stepper:
    """A stepper on a fresh hydrostatic layer 6 dp deep (flat floor, periodic)."""
    num = Numerics(dp=dp, c0=8.0, h_over_dp=h_over_dp)
    phases = PhaseTable([Phase("surge", 1000.0, 58.0, 35.0, 0.33, 1e4)])
    scene = build_scene({"type": "layer", "length": 0.2, "depth": 6 * dp}, phases, num)
    return Stepper(scene.particles, phases, num, scene.domain)


def report(st: Stepper, dp: float, pid: int, offsets) -> None:
    """Print ``a_z`` of particle ``pid`` at each offset [dp], the stiffness and the
    static equilibrium height."""
    pa = st.pa
    slot = int(np.flatnonzero(pa.pid == pid)[0])
    x0, z0, p0 = float(pa.x[slot]), float(pa.z[slot]), float(pa.p[slot])
    off = np.asarray(offsets)
    acc = np.array([normal_accel(st, int(pid), z0 + o * dp) for o in off])
    slope, icept = np.polyfit(z0 / dp + off, acc, 1)
    zeq = -icept / slope if slope != 0.0 else math.nan
    row = " ".join(f"{v:7.2f}" for v in acc)
    print(f"  pid {pid} at x {x0:.3f} m, {z0 / dp:.3f} dp, p {p0:.0f} Pa: "
          f"a_z {row} m/s2; stiffness {-slope / 10:.2f} m/s2 per 0.1 dp, "
          f"static equilibrium at {zeq:.2f} dp")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--threads", type=int, default=2)
    sub = ap.add_subparsers(dest="source", required=True)
    s = sub.add_parser("state", help="particles of a saved state")
    s.add_argument("state")
    s.add_argument("--x", nargs=2, type=float, default=(-1.4, -1.15),
                   help="x window [m] (default: the reservoir's residue)")
    s.add_argument("--band", nargs=2, type=float, default=(0.2, 0.6),
                   help="heights above the floor surface [dp] of the particles to move")
    s.add_argument("--count", type=int, default=3, help="particles to move")
    s.add_argument("--offsets", nargs="+", type=float, default=OFFSETS, help="[dp]")
    lat = sub.add_parser("lattice", help="the first row of a fresh hydrostatic layer")
    lat.add_argument("--h-over-dp", nargs="+", type=float, default=(1.3, 2.8))
    lat.add_argument("--offsets", nargs="+", type=float, default=OFFSETS, help="[dp]")
    a = ap.parse_args(argv)
    numba.set_num_threads(a.threads)
    if a.source == "lattice":
        for hr in a.h_over_dp:
            st = stepper_lattice(hr)
            pa, dp = st.pa, st.num.dp
            first = np.flatnonzero((pa.kind == KIND_FLUID) & (pa.z < dp))
            mid = first[np.argmin(np.abs(pa.x[first] - 0.1))]
            print(f"fresh layer, h/dp {hr:g}:")
            report(st, dp, int(pa.pid[mid]), a.offsets)
        return
    st, dp = stepper_at_rest(a.state)
    pa = st.pa
    fl = pa.kind == KIND_FLUID
    sel = (fl & (pa.x > a.x[0]) & (pa.x < a.x[1])
           & (pa.z >= a.band[0] * dp) & (pa.z < a.band[1] * dp))
    pids = pa.pid[sel][np.argsort(pa.x[sel])]
    if not len(pids):
        raise SystemExit("no particle in that window and band")
    pids = pids[np.linspace(0, len(pids) - 1, min(a.count, len(pids))).astype(int)]
    print(f"{a.state}: h/dp {st.h / dp:g}, {int(sel.sum())} particles in the band")
    for pid in pids:
        report(st, dp, int(pid), a.offsets)


if __name__ == "__main__":
    main()
