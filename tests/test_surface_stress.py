"""The upper-layer measure of `benchmarks/surface_stress.py` (README *Convergence*, "What the
free surface's pressure is"): on a synthetic stretched layer with exact answers, an
incompressible traction-free layer reads a divergence-free field and a zero normal
traction residual, a dilating one reads its dilatation; and the traction-free surface
pressure is the Herschel-Bulkley stress of pure extension."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

_BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(_BENCH))
_spec = importlib.util.spec_from_file_location("surface_stress", _BENCH / "surface_stress.py")
surface_stress = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(surface_stress)

DP = 0.001
ROWS = 30
RHO_G_COS = 1000.0 * 9.81 * np.cos(np.radians(20.0))
EPS = 0.01  # s^-1, the stretching rate
MU = 3000.0  # Pa s


def _layer(dw_dz: float):
    """A 30 mm lattice layer over the body stretched at EPS, its normal stress
    2 MU dw_dz, its pressure hydrostatic plus that stress (the traction-free balance)."""
    i, k = np.meshgrid(np.arange(800), np.arange(ROWS))
    x = -0.9 + (i.ravel() + 0.5) * DP
    z = (k.ravel() + 0.5) * DP
    depth = ROWS * DP - z
    u = 0.01 + EPS * (x + 0.5)
    tzz = np.full_like(x, 2.0 * MU * dw_dz)
    p = RHO_G_COS * depth + tzz
    return x, z, u, p, tzz, np.full_like(x, MU)


@pytest.mark.parametrize("dilatation", [0.0, 0.7])
def test_a_stretched_layer_reads_its_rates_and_balance(dilatation):
    dw_dz = -EPS * (1.0 - dilatation)
    prof = surface_stress.layer_profile(*_layer(dw_dz), DP, RHO_G_COS)
    assert prof.shape == (surface_stress.BINS, len(surface_stress.COLUMNS))
    np.testing.assert_allclose(prof[:, 0], EPS, rtol=1e-9)
    np.testing.assert_allclose(prof[:, 1], dw_dz, rtol=1e-9)
    np.testing.assert_allclose(prof[:, 2], dilatation, atol=1e-9)
    np.testing.assert_allclose(prof[:, 3], 2.0 * MU * dw_dz, rtol=1e-9)  # p - hyd
    np.testing.assert_allclose(prof[:, 5], 0.0, atol=1e-9)  # -p + tau_zz + hyd


def test_the_traction_free_surface_pressure_is_the_extension_stress():
    tau_y, k, n, mu_reg = 58.0, 35.0, 0.33, 1e4
    expected = -(tau_y + k * (2 * EPS) ** n)  # yielded: mu_reg 2 EPS = 200 Pa is more
    assert surface_stress.traction_free_pressure(EPS, tau_y, k, n, mu_reg) == \
        pytest.approx(expected, rel=1e-12)
    # below the regularisation's rate it is the capped viscosity's stress
    assert surface_stress.traction_free_pressure(1e-4, tau_y, k, n, mu_reg) == \
        pytest.approx(-mu_reg * 2e-4, rel=1e-12)
