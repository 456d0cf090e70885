"""Momentum: the pair forces are equal and opposite (property test on random clouds)."""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sph.integrate import Stepper
from sph.options import Domain, Numerics
from sph.particles import KIND_FLUID, Particles, Phase, PhaseTable


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), h_over_dp=st.sampled_from([1.3, 2.0, 2.8]))
def test_internal_forces_conserve_momentum(seed, h_over_dp):
    # A perturbed lattice, periodic in x, free above and below, no gravity, random
    # velocities and two phases: pressure, HB stress (hybrid operator), density
    # diffusion and the lattice normalisation all act, and every pair term is
    # antisymmetric, so sum_i m_i a_i must vanish to round-off: relative to
    # sum_i m_i |a_i| it is ~1e-16 per pair sum; 1e-10 leaves room for 1e5 terms.
    rng = np.random.default_rng(seed)
    dp, nx, nz = 1e-3, 24, 12
    X, Z = np.meshgrid((np.arange(nx) + 0.5) * dp, (np.arange(nz) + 0.5) * dp, indexing="ij")
    x = X.ravel() + rng.uniform(-0.2, 0.2, X.size) * dp
    z = Z.ravel() + rng.uniform(-0.2, 0.2, X.size) * dp
    n = x.size
    rho = 1000.0 * (1 + rng.uniform(-0.01, 0.01, n))
    pa = Particles.from_arrays(
        x=x, z=z, kind=np.full(n, KIND_FLUID), phase=rng.integers(0, 2, n), rho=rho,
        mass=rho * dp * dp, u=rng.normal(0, 0.1, n), w=rng.normal(0, 0.1, n))
    phases = PhaseTable([Phase("a", 1000.0, 58.0, 35.0, 0.33, 100.0),
                         Phase("b", 1000.0, 18.0, 35.0, 0.33, 100.0)])
    num = Numerics(dp=dp, c0=5.0, h_over_dp=h_over_dp, g=0.0)
    dom = Domain(0.0, nx * dp, -0.05, 0.05, periodic_x=True)
    stp = Stepper(pa, phases, num, dom)
    m = stp.pa.mass
    fx, fz = m * stp.pa.ax, m * stp.pa.az
    scale = np.sum(np.hypot(fx, fz))
    assert scale > 0
    assert abs(fx.sum()) < 1e-10 * scale
    assert abs(fz.sum()) < 1e-10 * scale
