"""The measures of `benchmarks/bed_front.py` (README *Convergence*, "What does not
converge is when the bulge forms"), on a synthetic bed run whose answers are known: a
bulge front moving at 25 mm/s above z = 0, two bed particles riding under the surge's
nose with known stresses, and a buried bed particle at rest."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from tests._synthetic import frames

_spec = importlib.util.spec_from_file_location(
    "bed_front", Path(__file__).resolve().parents[1] / "benchmarks" / "bed_front.py")
bed_front = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bed_front)

DP = 0.001


def _run(tmp_path: Path) -> Path:
    t = np.round(np.arange(0.0, 10.0 + 1e-9, 0.05), 10)
    xs = -0.01 + 0.01 * t  # the surge front, 10 mm/s
    # particles: surge front, bulge front (bed above z = 0, 25 mm/s, passes 50 / 100 /
    # 150 mm at 1.16 / 3.16 / 5.16 s, so first in the frames of 1.20 / 3.20 / 5.20 s),
    # two bed particles 5 mm ahead of the surge front under the surface, a bed at rest
    x = np.stack([xs, 0.021 + 0.025 * t, xs + 0.005, xs + 0.005, np.full(t.size, 0.28)], 1)
    z = np.array([0.0005, 0.003, -0.0005, -0.0015, -0.005])
    u = np.array([0.01, 0.025, 0.01, 0.01, 0.0])
    stress = np.array([0.0, 0.0, 116.0, 29.0, 58.0])  # yield ratios 2, 0.5, 1 at 58 Pa
    phase = np.array([0, 1, 1, 1, 1])
    d = tmp_path / "bed"
    d.mkdir()
    frames(t, x, z, u, phase, stress=stress, dp=DP, h_b=0.012).to_netcdf(d / "frames.nc")
    return d


def test_the_bed_front_measures(tmp_path):
    out = bed_front.level(_run(tmp_path))
    # float32 positions: a micrometre
    assert out["bed front at 10 s [mm]"] == pytest.approx(271.0, abs=1e-3)
    assert out["surge front at 10 s [mm]"] == pytest.approx(90.0, abs=1e-3)
    assert out["bed front passes 50 mm at [s]"] == pytest.approx(1.20)
    assert out["bed front passes 100 mm at [s]"] == pytest.approx(3.20)
    assert out["bed front passes 150 mm at [s]"] == pytest.approx(5.20)
    assert out["bed front's speed over 8-10 s [mm/s]"] == pytest.approx(25.0, abs=1e-3)
    assert out["bed front's advance from 6 s to 10 s [mm]"] == pytest.approx(100.0, abs=1e-3)
    # the highest bed particle ahead of the surge: the bulge front's centre + dp / 2
    assert out["crest ahead of the surge at 10 s [mm]"] == pytest.approx(3.5, abs=1e-3)
    # near the nose: the two riding particles (2 and 0.5), not the bed at rest (1)
    assert out["bed's |tau|/tau_y near the surge front at 3 s, largest"] == pytest.approx(2.0)
    assert out["bed's |tau|/tau_y near the surge front at 3 s, 90th pct"] == pytest.approx(
        0.5 + 0.9 * 1.5)
    # mobile: the bulge front and the two riders, 1 mm^2 each, mean U_x 15 mm/s
    assert out["mobile bed at 10 s, volume per width [mm^2]"] == pytest.approx(3.0)
    assert out["mobile bed at 10 s, mean U_x [mm/s]"] == pytest.approx(15.0, rel=1e-6)
    assert out["mobile bed at 10 s, deepest centre [mm]"] == pytest.approx(-1.5, abs=1e-4)
