"""How firmly the floor holds the first fluid row at its height (README 'Tensile clumping',
At the study's kernel size; `benchmarks/wall_stiffness.py` measures the same on saved
states).

The first-row particle of a fresh hydrostatic layer (6 dp deep, dp 8 mm, flat floor) is
moved 0.1 dp up and down with every velocity zero; the solver's own passes (the walls'
extrapolated pressure, the force pass) give its wall-normal acceleration. The hold must
beat the largest static imbalance measured on a disordered resting residue, 0.6 m/s2
(the `xcoarse` flume's reservoir after the dam break, 2026-12-24), within 0.1 dp:
a stiffness of at least 0.6 m/s2 per 0.1 dp. At h/dp 1.3 it is 6.1; at the study's 2.8
it is 0.37, and there the residue sinks into the floor. ``numerics.wall_hold``
(`sph.walls.wall_hold`) adds a push below the row's lattice height, dp/2 from the wall
surface, and nothing from there on: with the `paper` preset's 2 the stiffness at h/dp 2.8
is 11 (2026-12-24).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from sph.integrate import Stepper
from sph.options import Numerics
from sph.particles import KIND_FLUID, Phase, PhaseTable
from sph.scenes import build_scene

DP = 0.008
# the largest static imbalance on a disordered resting residue [m/s2] (module docstring)
IMBALANCE = 0.6
# the study's numerics keep the first row held (config/presets/paper.yaml)
PAPER_HOLD = yaml.safe_load((Path(__file__).resolve().parents[1] / "config" / "presets"
                             / "paper.yaml").read_text())["numerics"]["wall_hold"]


def first_row_accelerations(h_over_dp: float, hold: float = 0.0) -> list[float]:
    """The first row's particle's ``a_z`` [m/s2] moved by -0.1, 0 and +0.1 dp."""
    num = Numerics(dp=DP, c0=8.0, h_over_dp=h_over_dp, wall_hold=hold)
    phases = PhaseTable([Phase("surge", 1000.0, 58.0, 35.0, 0.33, 1e4)])
    scene = build_scene({"type": "layer", "length": 0.2, "depth": 6 * DP}, phases, num)
    st = Stepper(scene.particles, phases, num, scene.domain)
    pa = st.pa
    first = np.flatnonzero((pa.kind == KIND_FLUID) & (pa.z < DP))
    pid = pa.pid[first[np.argmin(np.abs(pa.x[first] - 0.1))]]
    acc = []
    for dz in (-0.1 * DP, 0.0, 0.1 * DP):
        slot = np.flatnonzero(pa.pid == pid)[0]
        pa.z[slot] += dz
        st._force_rebuild = True
        st._neighbours()
        st._gradient(st.fluid_rows)
        st._forces(False, False)
        slot = np.flatnonzero(pa.pid == pid)[0]      # the rebuild re-sorts the slots
        acc.append(float(pa.az[slot]))
        pa.z[slot] -= dz
    return acc


def first_row_hold(h_over_dp: float, hold: float = 0.0) -> tuple[float, float]:
    """``(a_z at the lattice height, stiffness per 0.1 dp)`` of the first row [m/s2]."""
    acc = first_row_accelerations(h_over_dp, hold)
    return acc[1], 0.5 * (acc[0] - acc[2])


def test_floor_holds_the_first_row_at_the_default_kernel():
    a0, stiffness = first_row_hold(1.3)
    # measured 2026-12-24: -0.03 m/s2 and 6.1 m/s2 per 0.1 dp; the lattice height is an
    # equilibrium to 1 % of gravity and the hold is ten times the imbalance's need
    assert abs(a0) < 0.1
    assert stiffness > IMBALANCE


def test_floor_hardly_holds_the_first_row_at_the_study_kernel_without_the_hold():
    # measured 2026-12-24: 0.37 m/s2 per 0.1 dp, the cause of the residue's sink
    _, stiffness = first_row_hold(2.8)
    assert stiffness < IMBALANCE


def test_wall_hold_holds_the_first_row_at_the_study_kernel():
    # the paper preset's wall_hold 2: 11 m/s2 per 0.1 dp measured, 2026-12-24 (the hold
    # alone: 2 |p| (0.2 / dp) / rho / 2 with the row's p = 431 Pa, 10.8)
    _, stiffness = first_row_hold(2.8, PAPER_HOLD)
    assert stiffness > IMBALANCE


def test_wall_hold_does_nothing_from_the_lattice_height_on():
    # at and above dp/2 from the wall surface the hold is exactly zero: an ordered layer,
    # and every run with it off, are bitwise as before
    off = first_row_accelerations(2.8)
    on = first_row_accelerations(2.8, PAPER_HOLD)
    assert on[1:] == off[1:]
    assert on[0] > off[0]
