"""Resolved numerical options and domain description, as frozen dataclasses.

They are built from a validated run file by `sph.config` (where every default is
documented) and are all a `Stepper` needs besides the particles and phases.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Shifting:
    """Particle shifting (`sph.shifting`)."""

    enabled: bool = True
    coefficient: float = -10.0
    surface_threshold: float = 1.5
    clamp: float = 0.1
    consistent: bool = False
    spread: bool = False
    scheme: str = "lind"
    tensile_r: float = 0.2


@dataclass(frozen=True)
class Numerics:
    """Numerical parameters of a run (SI units)."""

    dp: float
    c0: float
    h_over_dp: float = 1.3
    mach_max: float = 0.1               # c0: auto (sph.soundspeed)
    density_variation_max: float = 0.005
    expected_velocity: float | None = None
    gamma: float = 7.0
    cfl: float = 0.2
    time_stepping: str = "dual"
    advection_cfl: float = 0.25
    advection_step_max: float = 20.0
    viscous_preconditioner: str = "auto"
    rho_min: float = 500.0
    rho_max: float = 3000.0
    density_diffusion: float = 0.1
    density_diffusion_scheme: str = "fourtakas"
    artificial_viscosity: float = 0.0
    viscosity: str = "implicit"
    implicit_tolerance: float = 2e-7
    implicit_relative_tolerance: float = 1e-3
    implicit_max_iterations: int = 500
    viscous_operator: str = "hybrid"
    lattice_normalisation: bool = True
    integrator: str = "symplectic"
    shifting: Shifting = Shifting()
    wall_beta_max: float = 2.0
    wall_pressure: str = "clipped"
    wall_hold: float = 0.0
    neighbour_skin: float = 0.2
    kappa: float = 1e-3
    dt_min: float = 1e-9
    g: float = 9.81
    slope_deg: float = 0.0

    @property
    def h(self) -> float:
        return self.h_over_dp * self.dp

    @property
    def gravity(self) -> tuple[float, float]:
        """``(g sin(theta), -g cos(theta))`` in the channel frame [m s-2]."""
        t = math.radians(self.slope_deg)
        gx = self.g * math.sin(t)
        gz = -self.g * math.cos(t)
        # exact zeros for the axis-aligned cases (cos 90 deg is not 0 in floating point)
        return (0.0 if abs(gx) < 1e-12 * self.g else gx,
                0.0 if abs(gz) < 1e-12 * self.g else gz)


@dataclass(frozen=True)
class Domain:
    """Where particles may be: a box, periodic along x or not, with an optional outflow.

    A fluid particle outside the box stops the run (it escaped), except past
    ``outflow_x``, where it leaves the simulation and is masked in the outputs.
    """

    xmin: float
    xmax: float
    zmin: float
    zmax: float
    periodic_x: bool = False
    outflow_x: float = math.inf

    @property
    def lx(self) -> float:
        return self.xmax - self.xmin
