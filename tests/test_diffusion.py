"""The density diffusion's brackets and the renormalised density gradient (`sph.diffusion`,
`sph.equations.density_gradient_pass`): what each scheme leaves alone, exactly."""
import numpy as np
import pytest

from sph.diffusion import antuono_bracket, fourtakas_bracket
from sph.equations import GRADIENT_DET_MIN, density_gradient_pass
from sph.kernels import wendland_f
from sph.particles import KIND_FLUID, KIND_WALL

DP = 0.01
H = 1.3 * DP


def patch(nx=16, nz=8, jitter=0.2, seed=3):
    """A jittered lattice block with its top a free surface and a wall row below it."""
    rng = np.random.default_rng(seed)
    xs, zs = np.meshgrid(DP * (np.arange(nx) + 0.5), DP * (np.arange(nz) + 0.5))
    x = xs.ravel() + jitter * DP * rng.uniform(-1, 1, xs.size)
    z = zs.ravel() + jitter * DP * rng.uniform(-1, 1, zs.size)
    xw = DP * (np.arange(nx) + 0.5)
    x = np.concatenate([x, xw])
    z = np.concatenate([z, np.full(nx, -0.5 * DP)])
    kind = np.concatenate([np.full(xs.size, KIND_FLUID), np.full(nx, KIND_WALL)]).astype(np.int8)
    return x, z, kind


def neighbours(x, z):
    """Every pair within 2h (brute force), as the solver's padded list."""
    d2 = (x[:, None] - x[None, :]) ** 2 + (z[:, None] - z[None, :]) ** 2
    near = (d2 < (2 * H) ** 2) & ~np.eye(x.size, dtype=bool)
    nn = near.sum(axis=1).astype(np.int32)
    nbr = np.zeros((x.size, int(nn.max())), dtype=np.int32)
    for i in range(x.size):
        js = np.flatnonzero(near[i])
        nbr[i, :js.size] = js
    return nbr, nn


def gradient(x, z, rho, kind, phase):
    nbr, nn = neighbours(x, z)
    grx, grz = np.zeros(x.size), np.zeros(x.size)
    density_gradient_pass(x.size, x, z, rho, np.full(x.size, DP * DP), kind, phase, nbr, nn,
                          H, False, 1.0, grx, grz)
    return grx, grz


def fitted(x, z, kind, phase):
    """The fluid rows whose M is well conditioned (those the pass fits)."""
    nbr, nn = neighbours(x, z)
    ok = np.zeros(x.size, bool)
    for i in np.flatnonzero(kind == KIND_FLUID):
        m = np.zeros((2, 2))
        for j in nbr[i, :nn[i]]:
            if kind[j] != KIND_FLUID or phase[j] != phase[i]:
                continue
            r = np.array([x[i] - x[j], z[i] - z[j]])
            if r @ r >= (2 * H) ** 2:
                continue
            m -= DP * DP * np.outer(r, wendland_f(np.sqrt(r @ r), H) * r)
        ok[i] = np.linalg.det(m) >= GRADIENT_DET_MIN
    return ok


def test_renormalised_gradient_is_exact_for_a_linear_field_up_to_the_free_surface():
    # rho = 1000 + 50 x + 80 z [kg m-3, x and z in m] on a jittered block: the fitted
    # gradient is (50, 80) to round-off at every fluid particle it fits, the surface rows
    # (a cut kernel) included; the wall row is left out of the fit and gets 0
    x, z, kind = patch()
    phase = np.zeros(x.size, np.int32)
    rho = 1000.0 + 50.0 * x + 80.0 * z
    grx, grz = gradient(x, z, rho, kind, phase)
    ok = fitted(x, z, kind, phase)
    fluid = kind == KIND_FLUID
    assert ok.sum() > 0.9 * fluid.sum()
    top = fluid & (z > z[fluid].max() - DP)
    assert (ok & top).sum() > 0.8 * top.sum()          # the surface row is fitted too
    np.testing.assert_allclose(grx[ok], 50.0, rtol=1e-9)
    np.testing.assert_allclose(grz[ok], 80.0, rtol=1e-9)
    assert (grx[~ok] == 0.0).all() and (grz[~ok] == 0.0).all()


def test_gradient_stays_within_a_phase():
    # two phases side by side, each its own linear field with a jump between them: each
    # phase's gradient is its own field's, the jump does not leak across
    x, z, kind = patch(nx=20)
    phase = (x > 0.1).astype(np.int32)
    rho = np.where(phase == 0, 1000.0 + 30.0 * z, 1100.0 - 40.0 * x)
    grx, grz = gradient(x, z, rho, kind, phase)
    ok = fitted(x, z, kind, phase)
    a, b = ok & (phase == 0), ok & (phase == 1)
    np.testing.assert_allclose(grx[a], 0.0, atol=1e-9)
    np.testing.assert_allclose(grz[a], 30.0, rtol=1e-9)
    np.testing.assert_allclose(grx[b], -40.0, rtol=1e-9)
    np.testing.assert_allclose(grz[b], 0.0, atol=1e-9)


@pytest.mark.parametrize("dx, dz", [(0.004, -0.007), (-0.01, 0.002), (0.0, 0.012)])
def test_what_each_bracket_leaves_alone(dx, dz):
    # (dx, dz) = r_i - r_j. A hydrostatic pair in the tilted frame (gravity (g sin t,
    # -g cos t), rho_j - rho_i = rho_i g . (r_j - r_i) / c_i^2): Fourtakas's bracket is 0.
    # A density gradient along the slope (a layer whose pressure follows its depth, not
    # g): Fourtakas's is not 0, Antuono's (with the field's gradient) is, as for any
    # linear field
    t = np.radians(20.0)
    gx, gz = 9.81 * np.sin(t), -9.81 * np.cos(t)
    ri, c2 = 1001.0, 64.0
    rj = ri + ri * (gx * -dx + gz * -dz) / c2
    assert fourtakas_bracket(ri, rj, 1.0 / c2, gx, gz, dx, dz) == pytest.approx(0.0, abs=1e-12)
    ax, az = 7.0, -3.0                                   # a linear field's gradient
    rj = ri + ax * -dx + az * -dz
    assert antuono_bracket(ri, rj, ax, az, ax, az, dx, dz) == pytest.approx(0.0, abs=1e-12)
    along = ri + ax * -dx                                # a gradient along the slope only
    assert abs(fourtakas_bracket(ri, along, 1.0 / c2, gx, gz, dx, dz)) > 0.1
    assert antuono_bracket(ri, along, ax, 0.0, ax, 0.0, dx, dz) == pytest.approx(0.0,
                                                                                 abs=1e-12)
