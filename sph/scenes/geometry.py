"""Geometry helpers shared by the scene builders."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..eos import tait_density
from ..options import Domain, Numerics
from ..particles import KIND_FLUID, KIND_WALL, Particles, PhaseTable


@dataclass
class Scene:
    """Particles, the domain, and facts about the set-up worth recording."""

    particles: Particles
    domain: Domain
    info: dict = field(default_factory=dict)


def wall_layers(num: Numerics) -> int:
    """Wall layers for the kernel support: ``ceil(2h/dp)``, so no fluid particle sees
    the end of the wall."""
    return int(math.ceil(2.0 * num.h / num.dp - 1e-9))


def lattice(x0, x1, z0, z1, dp):
    """Cell-centred square lattice filling ``[x0, x1] x [z0, z1]``."""
    nx = int(round((x1 - x0) / dp))
    nz = int(round((z1 - z0) / dp))
    xs = x0 + (np.arange(nx) + 0.5) * dp
    zs = z0 + (np.arange(nz) + 0.5) * dp
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    return X.ravel(), Z.ravel()


def box_walls(x0, x1, z0, z1, dp, layers, floor=True, left=True, right=True, top=False,
              periodic=False):
    """Wall particles around the box ``[x0, x1] x [z0, z1]`` on the chosen sides.

    Particles sit on the fluid's lattice outside the box, ``layers`` deep. Each gets the
    inward normal and depth of the nearest point of the box surface (diagonal in the
    corners). With ``periodic`` the floor and top span the period and there are no sides.
    Returns ``x, z, nx, nz, depth``.
    """
    ext = layers * dp
    xa = x0 if periodic else x0 - ext * left
    xb = x1 if periodic else x1 + ext * right
    za = z0 - ext * floor
    zb = z1 + ext * top
    X, Z = lattice(xa, xb, za, zb, dp)
    inside = (X > x0) & (X < x1) & (Z > z0) & (Z < z1)
    if periodic:
        inside = (Z > z0) & (Z < z1)
    keep = ~inside
    X, Z = X[keep], Z[keep]
    qx = X if periodic else np.clip(X, x0, x1)
    qz = np.clip(Z, z0, z1)
    dx, dz = qx - X, qz - Z
    d = np.hypot(dx, dz)
    return X, Z, dx / d, dz / d, d


def hydrostatic_particles(fx, fz, fp, wx, wz, wnx, wnz, wd, phase_index, phases: PhaseTable,
                          num: Numerics) -> Particles:
    """Particles with hydrostatic densities: fluid pressure ``fp`` [Pa] sets the density
    through the Tait law and the mass is ``rho dp^2``, so the lattice is in equilibrium
    as laid out (no settling, no loss of depth)."""
    rho0 = phases.rho0[phase_index]
    rho_f = np.array([tait_density(p, rho0, num.c0, num.gamma) for p in fp])
    nf, nw = len(fx), len(wx)
    kind = np.concatenate([np.full(nf, KIND_FLUID), np.full(nw, KIND_WALL)])
    rho = np.concatenate([rho_f, np.full(nw, rho0)])
    zeros_f = np.zeros(nf)
    return Particles.from_arrays(
        x=np.concatenate([fx, wx]), z=np.concatenate([fz, wz]), kind=kind,
        phase=np.full(nf + nw, phase_index), rho=rho, mass=rho * num.dp**2,
        p=np.concatenate([fp, np.zeros(nw)]),
        wnx=np.concatenate([zeros_f, wnx]), wnz=np.concatenate([zeros_f, wnz]),
        wd=np.concatenate([zeros_f, wd]))
