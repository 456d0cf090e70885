"""Tait equation of state, ``P = B [(rho/rho0)^gamma - 1]`` with ``B = c0^2 rho0 / gamma``.

The density entering the pressure is clamped to ``[rho_min, rho_max]`` (the reference's
numerical guard); a particle whose density leaves that range stops the run (see
`sph.integrate`), so the clamp only keeps the last step's arithmetic finite.
"""
from ._jit import formula


@formula
def tait_b(rho0, c0, gamma):
    """Stiffness ``B = c0^2 rho0 / gamma`` [Pa]."""
    return c0 * c0 * rho0 / gamma


@formula
def tait_pressure(rho, rho0, c0, gamma, rho_min, rho_max):
    """Pressure [Pa] of density ``rho`` [kg m-3], clamped to ``[rho_min, rho_max]``."""
    r = min(max(rho, rho_min), rho_max)
    return tait_b(rho0, c0, gamma) * ((r / rho0) ** gamma - 1.0)


@formula
def tait_density(p, rho0, c0, gamma):
    """Inverse of the Tait law: density [kg m-3] at pressure ``p`` [Pa]."""
    x = 1.0 + p / tait_b(rho0, c0, gamma)
    if x <= 0.0:
        return 0.0
    return rho0 * x ** (1.0 / gamma)
