"""Treatments of the viscous stress, behind one interface.

A treatment decides (1) whether the force pass includes the stress divergence and
(2) which bound it puts on the time step, and (3) may correct the velocities after the
explicit update (`after_update`, a no-op here). `ExplicitViscosity` is the reference's
choice: the divergence is part of the explicit acceleration and the step honours the
viscous bound ``rho h^2 / mu`` of science.md eq. A.1. An implicit treatment (its own
issue) plugs in by excluding the divergence from the force pass and solving for it in
`after_update`; nothing else in the stepper changes.
"""
from __future__ import annotations


class ExplicitViscosity:
    """Explicit stress divergence; viscous time-step bound ``min_i rho_i h^2 / mu_i``."""

    name = "explicit"
    in_force_pass = True
    needs_gradient = True

    def dt_bound(self, h: float, max_mu_over_rho: float) -> float:
        """Viscous bound of eq. A.1 (before the CFL factor) [s]."""
        if max_mu_over_rho <= 0.0:
            return float("inf")
        return h * h / max_mu_over_rho

    def after_update(self, stepper, dt: float) -> None:
        """Nothing to do: the stress divergence was in the explicit acceleration."""


class NoViscosity(ExplicitViscosity):
    """No physical viscous stress (inviscid runs, e.g. with artificial viscosity only)."""

    name = "none"
    in_force_pass = False
    needs_gradient = False

    def dt_bound(self, h: float, max_mu_over_rho: float) -> float:
        return float("inf")


TREATMENTS = {"explicit": ExplicitViscosity, "none": NoViscosity}


def make_viscosity(name: str):
    """The viscosity treatment called ``name`` (see `TREATMENTS`)."""
    try:
        return TREATMENTS[name]()
    except KeyError:
        raise ValueError(f"unknown viscosity treatment {name!r}; "
                         f"allowed: {', '.join(TREATMENTS)}") from None
