"""The free-surface pressure measure of `benchmarks/surface_pressure.py` (README
*Convergence*, "Antuono's density diffusion"): a hydrostatic lattice layer reads zero,
and a layer whose top rows carry a known deficit reads that deficit there and zero
below."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_spec = importlib.util.spec_from_file_location(
    "surface_pressure",
    Path(__file__).resolve().parents[1] / "benchmarks" / "surface_pressure.py")
surface_pressure = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(surface_pressure)

DP = 0.001
ROWS = 30  # a 30 mm layer
RHO_G_COS = 1000.0 * 9.81 * np.cos(np.radians(20.0))


def _layer():
    i, k = np.meshgrid(np.arange(800), np.arange(ROWS))
    x = -0.9 + (i.ravel() + 0.5) * DP
    z = (k.ravel() + 0.5) * DP
    return x, z, RHO_G_COS * (ROWS * DP - z)  # p = 0 at the surface, dp/2 above the top


def test_a_hydrostatic_layer_reads_zero():
    x, z, p = _layer()
    top, rest = surface_pressure.deviation(x, z, p, DP, RHO_G_COS)
    assert top == pytest.approx(0.0, abs=1e-9)
    assert rest == pytest.approx(0.0, abs=1e-9)


def test_a_deficit_in_the_top_rows_reads_there_only():
    # the top four rows (depths 0.5-3.5 mm, under the 4 mm layer) 60 Pa below hydrostatic
    x, z, p = _layer()
    p = np.where(z > (ROWS - 4) * DP, p - 60.0, p)
    top, rest = surface_pressure.deviation(x, z, p, DP, RHO_G_COS)
    assert top == pytest.approx(-60.0, abs=1e-9)
    assert rest == pytest.approx(0.0, abs=1e-9)
