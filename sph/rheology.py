"""Regularised Herschel-Bulkley rheology (science.md section 1), dynamic SI units.

Conventions (the usual source of factor-of-two errors, validation.md section 0.1):

* velocity gradient ``G_ab = d u_a / d x_b``; shear-rate tensor ``gdot_ab = G_ab + G_ba``
  (this is ``2 D`` with ``D`` the rate-of-strain tensor);
* norm ``|gdot| = sqrt(0.5 sum_ab gdot_ab^2)``, so simple shear ``u = G z`` gives
  ``|gdot| = G``. The same norm is used for stresses: ``|tau| = sqrt(0.5 tau:tau)``;
* effective viscosity ``mu_eff = min(tau_y/|gdot| + k |gdot|^(n-1), mu_reg)``, and
  ``mu_reg`` where ``|gdot| = 0``; stress ``tau = mu_eff gdot``.

We use the full in-plane tensor ``G + G^T`` as science.md writes it, not the reference
code's 3D deviator (whose out-of-plane ``D_yy = -tr/3`` adds to ``|D|`` wherever
``div u != 0``); in 2D incompressible flow the two agree. Units: ``tau_y`` Pa, ``k``
Pa s^n, ``mu_reg`` Pa s. A Newtonian fluid of viscosity ``mu`` is ``tau_y = 0, k = mu,
n = 1`` (with ``mu_reg >= mu``).
"""
import math

import numpy as np

from ._jit import formula


@formula
def shear_rate_norm(gxx, gxz, gzz):
    """``|gdot|`` [s^-1] from the symmetric shear-rate tensor components ``gdot_ab``."""
    return math.sqrt(0.5 * (gxx * gxx + gzz * gzz) + gxz * gxz)


@formula
def hb_viscosity(gdot, tau_y, k, n, mu_reg):
    """Regularised HB effective viscosity [Pa s] at shear-rate norm ``gdot`` [s^-1]."""
    if gdot <= 0.0:
        return mu_reg
    mu = tau_y / gdot + k * gdot ** (n - 1.0)
    return min(mu, mu_reg)


@formula
def pair_viscosity(mu_i, mu_j):
    """Pair viscosity of the Morris operator, ``2 mu_ij`` with the harmonic mean
    ``mu_ij = 2 mu_i mu_j / (mu_i + mu_j)``.

    Harmonic, not arithmetic: across a yield surface ``mu`` jumps from ``mu_reg`` to a
    few Pa s, and the arithmetic mean would give a yielded particle next to the plug a
    pair viscosity of ``mu_reg / 2`` (implicit-viscosity.md section 1.8), which at the
    study's cap thickens the plug; the harmonic mean is flux-continuous across the jump
    (Cleary & Monaghan 1999) and equal to ``mu`` where it is uniform.
    """
    s = mu_i + mu_j
    return 4.0 * mu_i * mu_j / s if s > 0.0 else 0.0


def hb_viscosity_np(gdot, tau_y, k, n, mu_reg):
    """Vectorised `hb_viscosity` for numpy arrays (tests, figures)."""
    gdot = np.asarray(gdot, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = tau_y / gdot + k * gdot ** (n - 1.0)
    return np.where(gdot > 0.0, np.minimum(mu, mu_reg), mu_reg)
