"""The SPH shear-rate estimate on a prescribed simple-shear field (validation.md 6.5)."""
import numpy as np
import pytest

from sph import exact
from sph.integrate import Stepper
from sph.options import Numerics
from sph.particles import KIND_FLUID, Phase, PhaseTable
from sph.scenes import build_scene


@pytest.mark.parametrize("h_over_dp", [1.3, 2.8])
def test_simple_shear_rate(h_over_dp):
    gap, dp, G = 0.02, 0.001, 10.0
    num = Numerics(dp=dp, c0=10.0, h_over_dp=h_over_dp, slope_deg=90.0, g=0.0)
    phases = PhaseTable([Phase("carbopol", 1000.0, 58.0, 35.0, 0.33, 1e4)])
    sc = build_scene({"type": "channel", "length": 30 * dp * h_over_dp, "gap": gap,
                      "plate_velocity": G * gap}, phases, num)
    pa = sc.particles
    fl = pa.kind == KIND_FLUID
    pa.u[fl] = G * pa.z[fl]
    st = Stepper(pa, phases, num, sc.domain)     # evaluates the passes at t = 0
    fl = st.pa.kind == KIND_FLUID
    z = st.pa.z[fl]
    gd = st.pa.gdot[fl]
    interior = (z > 2 * num.h) & (z < gap - 2 * num.h)
    # Interior: the raw SPH gradient on a square lattice reads a linear field with the
    # lattice sum -sum_j V_j F_ij dz_ij^2 (0.974 at h = 1.3 dp, 1.000 at 2.8); the lattice
    # normalisation (sph.equations) divides it out, so 1 % (validation.md 6.5) is loose.
    np.testing.assert_allclose(gd[interior], G, rtol=1e-2)
    # tau = mu_eff(gdot) gdot: 132.8 Pa at 10 1/s (validation.md 0.1, the Couette stress)
    tau = np.abs(st.pa.txz[fl])
    np.testing.assert_allclose(tau[interior], 132.83, rtol=1e-2)
    np.testing.assert_allclose(tau[interior],
                               exact.capped_hb_stress(gd[interior], 58.0, 35.0, 0.33, 1e4),
                               rtol=1e-12)
    # next to the walls the mirror factor is capped (beta_max = 2), so the estimate is
    # only first-order there: these are the flagged boundary particles; it must stay
    # within 50 % and not blow up
    near = ~interior
    assert np.all(np.abs(gd[near] / G - 1.0) < 0.5)
