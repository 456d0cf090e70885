"""Wendland C2 smoothing kernel in 2D, support radius 2h.

``W(q) = alpha (1 - q/2)^4 (2q + 1)`` for ``0 <= q = r/h <= 2`` with ``alpha = 7/(4 pi h^2)``.
The gradient is returned as the scalar ``F(r)`` with ``grad_i W(r_ij) = F * (r_i - r_j)``;
``F = -5 alpha (1 - q/2)^3 / h^2`` has no ``1/r`` factor, so it is finite at ``r = 0``.
"""
import math

from ._jit import formula


@formula
def wendland_alpha(h):
    """2D normalisation constant ``7/(4 pi h^2)`` [m^-2]."""
    return 7.0 / (4.0 * math.pi * h * h)


@formula
def wendland_w(r, h):
    """Kernel value ``W(r)`` [m^-2]; zero beyond ``r = 2h``."""
    q = r / h
    if q >= 2.0:
        return 0.0
    a = 1.0 - 0.5 * q
    a2 = a * a
    return wendland_alpha(h) * a2 * a2 * (2.0 * q + 1.0)


@formula
def wendland_f(r, h):
    """Gradient factor ``F`` [m^-4]: ``grad_i W = F (r_i - r_j)``; zero beyond ``2h``."""
    q = r / h
    if q >= 2.0:
        return 0.0
    a = 1.0 - 0.5 * q
    return -5.0 * wendland_alpha(h) * a * a * a / (h * h)
