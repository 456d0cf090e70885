"""The packing measure of `benchmarks/surge_packing.py` (README *Convergence*, "How the
surge packs"): a layer's thickness from its centroid against its volume per length.

It is what the README's compaction numbers rest on, so it is checked on layers whose
answer is known: a lattice fills exactly the space its volumes say (1), a lattice
squeezed along z at the same volumes gives the squeeze, and a jittered one gives 1 to
within its sampling noise.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_spec = importlib.util.spec_from_file_location(
    "surge_packing", Path(__file__).resolve().parents[1] / "benchmarks" / "surge_packing.py")
surge_packing = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(surge_packing)

DP = 0.004
ROWS, COLUMNS = 9, 200  # a 36 mm layer over 0.8 m, as the coarse control's body


def _lattice() -> tuple[np.ndarray, np.ndarray]:
    i, k = np.meshgrid(np.arange(COLUMNS), np.arange(ROWS))
    return (-0.9 + (i.ravel() + 0.5) * DP, (k.ravel() + 0.5) * DP)


def _packing(x, z, squeeze=1.0):
    vol = np.full(x.size, DP * DP)
    return surge_packing._packing(x, z * squeeze, vol, np.ones(x.size), DP, -0.9, -0.1, 0.02)


def test_a_lattice_fills_its_volume():
    ratio, thickness, rho = _packing(*_lattice())
    assert ratio == pytest.approx(1.0, abs=1e-9)
    assert thickness == pytest.approx(ROWS * DP)
    assert rho == 1.0


def test_a_squeezed_lattice_gives_its_squeeze():
    # the same particles and volumes 3 % closer along z: 3 % thinner than their volume
    ratio, _, _ = _packing(*_lattice(), squeeze=0.97)
    assert ratio == pytest.approx(0.97, abs=1e-9)


def test_a_jittered_lattice_fills_its_volume():
    # +-0.3 dp offsets keep the number density: 1 within the centroid's sampling noise,
    # 0.3 dp / sqrt(12 n) per bin over 40 bins of 45 particles, about 1e-3 of 9 dp
    x, z = _lattice()
    rng = np.random.default_rng(3)
    x = x + rng.uniform(-0.3, 0.3, x.size) * DP
    z = z + rng.uniform(-0.3, 0.3, z.size) * DP
    ratio, _, _ = _packing(x, z)
    assert ratio == pytest.approx(1.0, abs=2e-3)
