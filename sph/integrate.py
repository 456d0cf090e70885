"""Time stepping: two schemes, a variable time step and the stability guards.

``numerics.time_stepping: acoustic`` (the reference's scheme) advances every quantity
with the acoustic step; ``dual`` (the default) separates the flow's time scale from the
sound's (Zhang, Rezavand & Hu 2020, "Dual-criteria time stepping for weakly compressible
SPH", J. Comput. Phys. 404, 109135, arXiv:1905.12302; as in SPHinXsys).

**Acoustic.** Symplectic scheme (the reference's, reference-implementation.md section 6),
per step: forces at ``n``; ``x^{n+1/2} = x^n + dt/2 v^n``, ``v^{n+1/2} = v^n + dt/2 a^n``,
``rho^{n+1/2} = rho^n + dt/2 Drho^n``; forces at ``n + 1/2``;
``v^{n+1} = v^n + dt a^{n+1/2}``, ``x^{n+1} = x^n + dt/2 (v^n + v^{n+1}) + shift``,
``rho^{n+1} = rho^n (2 - eps)/(2 + eps)`` with ``eps = -dt Drho^{n+1/2}/rho^{n+1/2}``.
``integrator: pec`` reuses the accelerations of the previous half-step in the predictor,
so each step costs one force evaluation (PySPH's PEC scheme; used by the peer benchmark).
Time step (science.md eq. A.1), over fluid particles:
``dt = A_CFL min[h/c0, rho h^2/mu (explicit viscosity only), sqrt(h/|a|), kappa rho0/|Drho/Dt|]``.
The viscous step of `sph.viscosity` is taken every step.

**Dual.** An *advection step* ``Dt`` follows the flow,
``Dt = C_ad min[h/|v|_max, h/sqrt(4 h |a|_max)]`` (``C_ad = numerics.advection_cfl``, 0.25
as in the paper; the acceleration term is that of SPHinXsys' ``AdvectionTimeStep``,
``|a|`` the total acceleration, viscous part included), at most ``advection_step_max``
acoustic times ``h/c0`` (a bound for a flow at rest), and on explicit viscous steps at
most ``A_CFL rho h^2/mu``. Inside it, *acoustic sub-steps* ``dt`` (eq. A.1 without the
viscous bound: ``A_CFL min[h/c0, sqrt(h/|a|), kappa rho0/|Drho/Dt|]``) carry the sound:
each is a step of the chosen integrator with pressure, continuity (density diffusion
included), the walls' extrapolated pressure, gravity and shifting recomputed (the
shifting sums come with the force pass), and the viscous acceleration ``a_v`` of the last
viscous step held fixed (SPHinXsys' "prior force"). Once per advection step, at its end,
comes what the flow carries: the gradient pass (velocity gradient, the HB viscosity, the
lattice normalisation ``binv``, the wall distances and the wall ghosts' viscosity,
all held over the next step's sub-steps), the viscous step, the guards. The neighbour
list is checked (and rebuilt, permuting the persistent arrays, ``binv`` and ``a_v``
among them) at every evaluation, as in the acoustic scheme.

*How the stiff viscosity enters* (``mu_reg = 1e4 Pa s`` makes ``mu Dt/(rho h^2)`` of order
1e3 in a plug). Three parts, each measured on the coarse control segment
(``sph bench --scene downstream-coarse``, README):

* **the viscous step** is one backward-Euler step of the whole advection step
  (`sph.implicit`): with ``v~`` the sub-steps' end velocity, ``v* = v~ - Dt a_v - d_v``
  is what the velocity would be without viscosity (``d_v`` the damping's share, below),
  and ``(M + Dt K) v^{n+1} = M v* + Dt f_w`` (Picard-frozen viscosity from the step's
  end, warm-started from ``v~``). Its acceleration ``a_v = (v^{n+1} - v*)/Dt`` is the
  next step's prior; the positions take the change of velocity as a trapezoid would,
  ``x += Dt/2 (v^{n+1} - v~)``. The velocity recursion is therefore backward Euler over
  ``Dt`` of the sub-steps' mean explicit force: L-stable (plug modes are damped within
  the step; plugs are rigid at every step's end), and a steady state is an exact fixed
  point for any ``Dt`` (at ``v^{n+1} = v^n`` the prior cancels the explicit force, the
  sub-steps do not move the velocity and the solve returns ``v^n``). So a resting layer
  stays at rest (at the capped law's creep), and a steady shear flow keeps its yield
  surfaces where the exact solutions put them (validation.md; the validation tests run
  under both schemes with the same tolerances).
* **the sub-step damping.** With the viscous force frozen, a plug would be inviscid for
  the acoustic deformation inside an advection step: measured, that left the surge 1.5 %
  slower and its profile 5 % off after 1 s at ``Dt = 30 h/c0`` (an exact backward-Euler
  response of the change of velocity at every sub-step removed it: 0.1 %). So each
  sub-step damps the change of velocity since the step began by one Jacobi sweep of
  backward Euler with the sub-step's ``dt`` on the Morris part of the operator
  (`sph.implicit.viscous_damping`: a convex combination of a particle's and its
  neighbours' changes, stable for any ``dt``; in a plug, 40 ``mu dt/(rho h^2)`` per
  sub-step, it takes out the particle-scale deformation). Its pair weights are those of
  the step's start (`sph.implicit.visc_pairs`, volumes made afresh from the densities so
  that a resumed run has the same), frozen over the sub-steps as the viscous step
  freezes its operator: a sweep is then a gather. Its velocity change ``d_v`` is
  kept aside and taken out of ``v*``: the viscous step computes the whole viscous
  response, the damping only shapes the sub-steps' trajectory.
* **the acceleration bound.** The lag of the frozen prior is first order; where
  particles accelerate it bites first: without SPHinXsys' bound ``h/sqrt(4 h |a|)``
  (twice as strict as ``sqrt(h/|a|)``) a cap of 15 ``h/c0`` ran 11 % fast after 1 s.

The walls enter the sub-steps through their pressure (Adami extrapolation, recomputed at
every evaluation: no penetration is acoustic) and the viscous step through the mirror
velocities and ghost viscosity of `sph.walls` (no-slip), exactly as in the acoustic
scheme. Explicit viscosity (``viscosity: explicit``, or the implicit treatment's explicit
steps in low-viscosity scenes) takes ``a_v`` as the explicit viscous acceleration at the
step's end, the same operator (`sph.implicit.explicit_accel`), and no damping. Steps end
exactly on the output times; advection steps and sub-steps are evened out within what
is left of an interval. A checkpoint is written between advection steps.

Guards (`sph.guards`) run after every (advection) step. The active bounds are counted and
reported (``dt_active_limit_counts`` for the acoustic steps or sub-steps,
``dt_advection_limit_counts`` for the advection steps).
"""
from __future__ import annotations

import math
import time

import numpy as np
from numba import prange

from ._jit import kernel
from .eos import tait_pressure
from .equations import density_gradient_pass, force_pass, gradient_pass, transpose_viscosity
from .guards import Unstable, check_state
from .implicit import apply_damping, explicit_accel, start_advection, viscous_damping
from .kernels import wendland_f, wendland_w
from .neighbours import Grid, NeighbourList, min_image
from .options import Domain, Numerics
from .particles import KIND_FLUID, KIND_OUT, KIND_WALL, Particles, PhaseTable
from .shifting import shift_displacement
from .viscosity import make_viscosity

__all__ = ["Stepper", "Unstable", "DT_LIMITS", "ADVECTION_LIMITS"]

DT_LIMITS = ("acoustic", "viscous", "force", "density")
ADVECTION_LIMITS = ("velocity", "acceleration", "viscous", "cap")
TIME_STEPPING = ("acoustic", "dual")


@kernel(parallel=True)
def update_pressure(n, kind, rho, p, phase, ph_rho0, c0, gamma, rho_min, rho_max):
    for i in prange(n):
        if kind[i] == KIND_FLUID:
            p[i] = tait_pressure(rho[i], ph_rho0[phase[i]], c0, gamma, rho_min, rho_max)


@kernel(parallel=True)
def update_volume(n, kind, mass, rho, vol, wall_volume):
    """Particle volumes ``m/rho`` (fluid) and ``dp^2`` (walls) for the pair passes."""
    for i in prange(n):
        vol[i] = mass[i] / rho[i] if kind[i] == KIND_FLUID else wall_volume


@kernel(parallel=True)
def predictor(n, kind, phase, x, z, u, w, rho, p, ax, az, drho, x0, z0, u0, w0, rho_n,
              dt, ph_rho0, c0, gamma, rho_min, rho_max, periodic, xlo, lx):
    """Save the ``n`` level and advance fluid particles by half a step."""
    hdt = 0.5 * dt
    for i in prange(n):
        if kind[i] != KIND_FLUID:
            continue
        x0[i] = x[i]
        z0[i] = z[i]
        u0[i] = u[i]
        w0[i] = w[i]
        rho_n[i] = rho[i]
        xi = x[i] + hdt * u[i]
        if periodic:
            if xi >= xlo + lx:
                xi -= lx
            elif xi < xlo:
                xi += lx
        x[i] = xi
        z[i] = z[i] + hdt * w[i]
        u[i] = u[i] + hdt * ax[i]
        w[i] = w[i] + hdt * az[i]
        rho[i] = rho[i] + hdt * drho[i]
        p[i] = tait_pressure(rho[i], ph_rho0[phase[i]], c0, gamma, rho_min, rho_max)


@kernel(parallel=True)
def corrector(n, kind, phase, x, z, u, w, rho, p, ax, az, drho, x0, z0, u0, w0, rho_n,
              dt, ph_rho0, c0, gamma, rho_min, rho_max, periodic, xlo, lx,
              shift_on, coef, tfs, clamp, h, dp, gcx, gcz, divr, outflow_x, shx, shz,
              tangential, gtx, gtz):
    """Complete the step from the ``n`` level; returns how many particles left."""
    n_out = 0
    for i in prange(n):
        if kind[i] != KIND_FLUID:
            continue
        un = u0[i] + dt * ax[i]
        wn = w0[i] + dt * az[i]
        eps = -drho[i] / rho[i] * dt
        rho[i] = rho_n[i] * (2.0 - eps) / (2.0 + eps)
        sx = 0.0
        sz = 0.0
        if shift_on:
            speed = math.sqrt(un * un + wn * wn)
            sx, sz = shift_displacement(gcx[i], gcz[i], gtx[i], gtz[i], divr[i], speed,
                                        dt, h, dp, coef, tfs, clamp, tangential)
        shx[i] = sx
        shz[i] = sz
        xi = x0[i] + 0.5 * dt * (u0[i] + un) + sx
        if periodic:
            if xi >= xlo + lx:
                xi -= lx
            elif xi < xlo:
                xi += lx
        x[i] = xi
        z[i] = z0[i] + 0.5 * dt * (w0[i] + wn) + sz
        u[i] = un
        w[i] = wn
        p[i] = tait_pressure(rho[i], ph_rho0[phase[i]], c0, gamma, rho_min, rho_max)
        if xi > outflow_x:
            kind[i] = KIND_OUT
            n_out += 1
    return n_out


@kernel(parallel=True)
def shift_density(n, x, z, kind, vol, rho, sx, sz, nbr, nn, h, periodic, lx, divr, tfs,
                  out, ramp):
    """Density change of a shift treated as a displacement in the continuity equation,
    ``rho_i sum_j V_j (dr_i - dr_j) . grad W_ij`` (walls do not shift)."""
    r2max = 4.0 * h * h
    for i in prange(n):
        if kind[i] != KIND_FLUID:
            out[i] = 0.0
            continue
        acc = 0.0
        for k in range(nn[i]):
            j = nbr[i, k]
            dx = min_image(x[i] - x[j], periodic, lx)
            dz = z[i] - z[j]
            r2 = dx * dx + dz * dz
            if r2 >= r2max:
                continue
            f = wendland_f(math.sqrt(r2), h)
            if kind[j] == KIND_FLUID:
                ddx = sx[i] - sx[j]
                ddz = sz[i] - sz[j]
            elif kind[j] == KIND_OUT:
                continue
            else:
                ddx = sx[i]
                ddz = sz[i]
            acc += vol[j] * f * (ddx * dx + ddz * dz)
        # free-surface particles (kernel truncated) keep their density: the shift's
        # switch (and, with ramp, its ramp); under delta-plus a surface particle moves
        # only by a close pair's inward part, its density left as the lattice's
        if ramp:
            out[i] = rho[i] * acc * min(max((divr[i] - tfs) / (2.0 - tfs), 0.0), 1.0)
        else:
            out[i] = rho[i] * acc if divr[i] >= tfs else 0.0


@kernel(parallel=True)
def spread_shift_density(n, x, z, kind, vol, rho, drs, divr, tfs, nbr, nn, h, periodic,
                         lx, out):
    """The shift's density change spread over each particle's kernel, conservatively:
    with ``s = drs / rho`` (minus the relative volume change),
    ``s_i + sum_j V_j W_ij (s_j - s_i)`` over the fluid particles ``div r >= tfs`` (the
    others, the free surface, keep their ``drs``).

    The raw change measures the lattice one particle at a time: in a violent flow its
    particle-scale part drives a particle-scale continuity rate of the opposite sign,
    about 50x the flow's, which the density-rate bound then follows (3-5x the steps of
    plain shifting). Spread over the kernel, that part is gone; the pair sum is
    antisymmetric, so ``sum_i V_i s_i`` (the shift's volume change, what keeps a film's
    thickness and a sealed fluid's pressure) is unchanged to rounding. README
    'Tensile clumping'."""
    r2max = 4.0 * h * h
    for i in prange(n):
        if kind[i] != KIND_FLUID or divr[i] < tfs:
            out[i] = drs[i]
            continue
        si = drs[i] / rho[i]
        acc = 0.0
        for k in range(nn[i]):
            j = nbr[i, k]
            if j == i or kind[j] != KIND_FLUID or divr[j] < tfs:
                continue
            dx = min_image(x[i] - x[j], periodic, lx)
            dz = z[i] - z[j]
            r2 = dx * dx + dz * dz
            if r2 >= r2max:
                continue
            acc += vol[j] * wendland_w(math.sqrt(r2), h) * (drs[j] / rho[j] - si)
        out[i] = rho[i] * (si + acc)


@kernel(parallel=True)
def apply_shift_density(n, kind, rho, drs, p, phase, ph_rho0, c0, gamma, rho_min, rho_max):
    for i in prange(n):
        if kind[i] == KIND_FLUID:
            rho[i] += drs[i]
            p[i] = tait_pressure(rho[i], ph_rho0[phase[i]], c0, gamma, rho_min, rho_max)


@kernel(parallel=True)
def dt_stats(n, kind, u, w, rho, mu, ax, az, drho):
    """Maxima over fluid particles: ``|a|^2``, ``|Drho/Dt|``, ``mu/rho``, ``|v|^2``."""
    a2 = 0.0
    dr = 0.0
    nu = 0.0
    v2 = 0.0
    for i in prange(n):
        if kind[i] != KIND_FLUID:
            continue
        a2 = max(a2, ax[i] * ax[i] + az[i] * az[i])
        dr = max(dr, abs(drho[i]))
        nu = max(nu, mu[i] / rho[i])
        v2 = max(v2, u[i] * u[i] + w[i] * w[i])
    return a2, dr, nu, v2


@kernel(parallel=True)
def clear2(n, a, b):
    """``a = b = 0``."""
    for i in prange(n):
        a[i] = 0.0
        b[i] = 0.0


@kernel(parallel=True)
def dual_finish(n, kind, x, z, u, w, vu, vw, dt, periodic, xlo, lx, outflow_x):
    """End of an advection step of length ``dt``: the velocity becomes ``(vu, vw)`` (the
    viscous step's solution; ``u, w`` themselves when nothing changed) and the positions
    take the trapezoid's share of that change, ``dt/2 (v_new - v)``; returns how many
    particles left."""
    n_out = 0
    for i in prange(n):
        if kind[i] != KIND_FLUID:
            continue
        un = vu[i]
        wn = vw[i]
        xi = x[i] + 0.5 * dt * (un - u[i])
        if periodic:
            if xi >= xlo + lx:
                xi -= lx
            elif xi < xlo:
                xi += lx
        x[i] = xi
        z[i] = z[i] + 0.5 * dt * (wn - w[i])
        u[i] = un
        w[i] = wn
        if xi > outflow_x:
            kind[i] = KIND_OUT
            n_out += 1
    return n_out


class Stepper:
    """Advances a particle state in time; owns the neighbour list and the timers."""

    def __init__(self, pa: Particles, phases: PhaseTable, num: Numerics, domain: Domain,
                 t: float = 0.0, steps: int = 0, restored: bool = False,
                 resume: dict | None = None):
        """``restored``: ``pa`` comes from a checkpoint (slots in list order, ``xref``,
        forces and rates of the last evaluation included), so the run continues exactly
        as if it had not been interrupted; ``resume`` is the checkpoint's
        `resume_attrs` then."""
        self.pa = pa
        radius, skin, width = self._configure(
            pa, phases, num, domain, t, steps,
            make_viscosity(num.viscosity, num.implicit_tolerance,
                           num.implicit_max_iterations, num.implicit_relative_tolerance),
            restored)
        self.nl = NeighbourList(self.grid, pa.n, radius, skin, width)
        update_pressure(pa.n, pa.kind, pa.rho, pa.p, pa.phase, phases.rho0, num.c0,
                        num.gamma, num.rho_min, num.rho_max)
        self._start(restored, resume)

    def _configure(self, pa, phases, num, domain, t, steps, visc,
                   restored: bool = False) -> tuple[float, float, int]:
        """The state every backend shares (options, counters, the grid); returns the
        neighbour list's ``(radius, skin, width)``."""
        self.phases = phases
        self.num = num
        self.domain = domain
        self.visc = visc
        if num.viscous_operator not in ("hybrid", "stress"):
            raise ValueError(f"unknown viscous operator {num.viscous_operator!r}")
        self.morris = num.viscous_operator == "hybrid"
        self.fluid_rows = self.visc.needs_gradient or num.shifting.enabled
        # delta-plus shifting's tensile weight R (0: the plain grad C of Lind's scheme)
        sh = num.shifting
        if sh.scheme not in ("lind", "delta-plus") or (sh.scheme == "delta-plus"
                                                       and not sh.tensile_r > 0.0):
            raise ValueError(f"shifting scheme {sh.scheme!r} with tensile_r {sh.tensile_r}: "
                             "lind, or delta-plus with tensile_r > 0")
        self.tensile_r = sh.tensile_r if sh.enabled and sh.scheme == "delta-plus" else 0.0
        # lattice normalisation range (sph.equations); 1 = off
        self.bn_lo, self.bn_hi = (0.97, 1.03) if num.lattice_normalisation else (1.0, 1.0)
        if num.integrator not in ("symplectic", "pec"):
            raise ValueError(f"unknown integrator {num.integrator!r}")
        if num.time_stepping not in TIME_STEPPING:
            raise ValueError(f"unknown time stepping {num.time_stepping!r}; allowed: "
                             f"{', '.join(TIME_STEPPING)}")
        self.dual = num.time_stepping == "dual"
        self.t = float(t)
        self.steps = int(steps)
        self.substeps = 0
        self.h = num.h
        self.gx, self.gz = num.gravity
        skin = num.neighbour_skin * self.h
        radius = 2.0 * self.h + skin
        self.grid = Grid.covering(domain.xmin, domain.xmax, domain.zmin, domain.zmax,
                                  radius, periodic=domain.periodic_x)
        width = int(math.pi * (radius / num.dp) ** 2 * 1.3) + 8
        self.timers = {"neighbours": 0.0, "pairs": 0.0, "integration": 0.0,
                       "viscous solve": 0.0}
        self.dt_active = dict.fromkeys(DT_LIMITS, 0)
        self.dt_advection_active = dict.fromkeys(ADVECTION_LIMITS, 0)
        self.last_dt = 0.0
        self.dt_stable = 0.0
        self.dt_flow = math.inf          # dual: the flow's advection bound [s]
        self._force_rebuild = True
        self._workspace = None
        wall = pa.kind == KIND_WALL
        self.moving_walls = bool(np.any(pa.u[wall] != 0.0) or np.any(pa.w[wall] != 0.0))
        self._rho0_ref = float(phases.rho0.min())
        return radius, skin, width

    def _start(self, restored: bool, resume: dict | None = None) -> None:
        """The first evaluation (or, from a checkpoint, the saved one) and the guards."""
        if restored:
            self._restore()
            if self.dual:
                resume = resume or {}
                self.substeps = int(resume.get("stepper_substeps", 0))
                self.dt_flow = float(resume.get("stepper_dt_flow", math.inf))
                self.visc.in_force_pass = bool(resume.get("stepper_explicit",
                                                          self.visc.in_force_pass))
        elif self.dual:
            self._pass_a_continued()
            self._substep_evaluate()
            self.advection_dt()                  # the flow's bound, for the choice
            if self.visc.start_dual(self):       # a_v changed: evaluate with it
                self._substep_evaluate()
        else:
            self.evaluate()
            mode = self.visc.in_force_pass
            self.visc.choose(self)
            if self.visc.in_force_pass != mode:    # the first step is an explicit one
                self.evaluate()
        self.check_guards(dt=None)

    # what the end-of-step gradient pass leaves for the next advection step
    _CARRIED = ("binv", "mu", "muw", "gdot", "txx", "txz", "tzz")

    def _pass_a_continued(self) -> None:
        """Dual, a fresh start: the gradient pass, except that particles of a saved state
        (``sph run --restart-from``; ``binv`` set, it is 0 in a new scene) keep what the
        run that saved them held over its next advection step, so that a restart goes on
        as that run would have."""
        kept = {k: self.pa.by_pid(k) for k in self._CARRIED}
        if not np.any(kept["binv"] > 0.0):
            self._pass_a()
            return
        self._pass_a()                       # (the list is built: slots re-sorted)
        host = self.pa
        pid = host.pid
        old = kept["binv"][pid] > 0.0
        for k, v in kept.items():
            getattr(host, k)[old] = v[pid][old]
        self._upload(self._CARRIED)
        self._stats = self._dt_stats(self.nl.n_active)

    def _upload(self, names) -> None:
        """The host arrays ``names`` are the state's again (nothing to do on the cpu)."""

    def _restore(self) -> None:
        """Continue a checkpoint: its neighbour list and the rates it saved."""
        pa = self.pa
        self.nl.restore(pa)
        self._force_rebuild = False
        self._stats = self._dt_stats(self.nl.n_active)

    def resume_attrs(self) -> dict:
        """Scalars a checkpoint must keep for `Stepper` to go on exactly (``resume``)."""
        if not self.dual:
            return {}
        return {"stepper_substeps": int(self.substeps), "stepper_dt_flow": self.dt_flow,
                "stepper_explicit": int(bool(self.visc.in_force_pass))}

    def stepping_record(self) -> dict:
        """``run.json``'s account of the time stepping (`sph.simulation`)."""
        if not self.dual:
            return {"time_stepping": "acoustic"}
        return {"time_stepping": "dual", "acoustic_substeps": int(self.substeps),
                "dt_advection_limit_counts": dict(self.dt_advection_active)}

    # -- forces ---------------------------------------------------------------
    def _neighbours(self) -> None:
        """Rebuild the list when it is due (timed as neighbour search)."""
        t0 = time.perf_counter()
        if self._force_rebuild or self.nl.needs_rebuild(self._state):
            self.nl.rebuild(self._state)
            self._force_rebuild = False
        self._sync()
        self.timers["neighbours"] += time.perf_counter() - t0

    def _gradient(self, fluid_rows: bool, flow: bool = True) -> None:
        """Pass A (`sph.equations.gradient_pass`; wall rows only unless ``fluid_rows``)
        and the transpose viscosity of the ``hybrid`` operator."""
        pa, num, ph, call = self._state, self.num, self._phase_arrays, self._call
        n, nl, g = self.nl.n_active, self.nl, self.grid
        call("update_volume", n, pa.kind, pa.mass, pa.rho, pa.vol, num.dp * num.dp)
        call("gradient_pass", n, pa.x, pa.z, pa.u, pa.w, pa.rho, pa.p, pa.vol, pa.kind,
             pa.phase, pa.wnx, pa.wnz, pa.wd, nl.nbr, nl.nn, self.h, num.dp,
             g.periodic, g.lx, self.gx, self.gz, num.wall_beta_max,
             ph.tau_y, ph.k, ph.n, ph.mu_reg,
             pa.txx, pa.txz, pa.tzz, pa.gdot, pa.mu, pa.cx, pa.cz,
             pa.gcx, pa.gcz, pa.divr, pa.wall_s, pa.qxx, pa.qxz, pa.qzx, pa.qzz,
             pa.binv, pa.muw, self.bn_lo, self.bn_hi, fluid_rows, flow,
             self.tensile_r, pa.gtx, pa.gtz, num.wall_pressure == "clipped")
        if self.morris and fluid_rows:
            call("transpose_viscosity", n, pa.x, pa.z, pa.kind, pa.mu, nl.nbr, nl.nn,
                 self.h, g.periodic, g.lx, pa.mut, pa.qxx, pa.qxz, pa.qzx, pa.qzz)

    def _forces(self, visc_explicit: bool, prior: bool, shift_sums: bool = False) -> None:
        """Pass B (`sph.equations.force_pass`) and the time step's maxima."""
        pa, num, ph, call = self._state, self.num, self._phase_arrays, self._call
        n, nl, g = self.nl.n_active, self.nl, self.grid
        if self.morris:
            s = (pa.qxx, pa.qxz, pa.qzx, pa.qzz)
        else:
            s = (pa.txx, pa.txz, pa.txz, pa.tzz)
        antuono = num.density_diffusion > 0.0 and num.density_diffusion_scheme == "antuono"
        if antuono:
            call("density_gradient_pass", n, pa.x, pa.z, pa.rho, pa.vol, pa.kind, pa.phase,
                 nl.nbr, nl.nn, self.h, g.periodic, g.lx, pa.grx, pa.grz)
        call("force_pass", n, pa.x, pa.z, pa.u, pa.w, pa.rho, pa.p, pa.vol, pa.kind,
             pa.phase, pa.wnx, pa.wnz, pa.wd, nl.nbr, nl.nn, self.h, num.dp,
             g.periodic, g.lx, self.gx, self.gz, num.c0, num.gamma,
             num.density_diffusion, num.artificial_viscosity,
             visc_explicit, self.morris, num.wall_beta_max, ph.rho0,
             pa.mu, pa.muw, pa.binv, *s, pa.cx, pa.cz, pa.ax, pa.az, pa.drho,
             prior, pa.avx, pa.avz, shift_sums, pa.gcx, pa.gcz, pa.divr, self.tensile_r,
             pa.gtx, pa.gtz, num.wall_hold, antuono, pa.grx, pa.grz)
        self._stats = self._dt_stats(n)

    def evaluate(self) -> None:
        """Both passes at the current state (rebuilding the list when needed): the
        acoustic scheme's force evaluation."""
        self._neighbours()
        t1 = time.perf_counter()
        self._gradient(self.fluid_rows)
        self._forces(self.visc.in_force_pass, False)
        self._sync()
        self.timers["pairs"] += time.perf_counter() - t1

    def _substep_evaluate(self) -> None:
        """Dual: an acoustic sub-step's evaluation. The walls' pressure and pass B with
        the frozen viscous acceleration; the gradient pass's other results (``binv``,
        ``mu``) are the advection step's."""
        self._neighbours()
        t1 = time.perf_counter()
        self._gradient(False)
        self._forces(False, True, self.num.shifting.enabled)
        self._sync()
        self.timers["pairs"] += time.perf_counter() - t1

    def _pass_a(self) -> None:
        """Dual: the gradient pass at the end of an advection step, and the maxima (its
        viscosities enter the explicit bound)."""
        self._neighbours()
        t1 = time.perf_counter()
        self._gradient(self.fluid_rows)
        self._stats = self._dt_stats(self.nl.n_active)
        self._sync()
        self.timers["pairs"] += time.perf_counter() - t1

    @property
    def stress_viscosity(self) -> np.ndarray:
        """The viscosity of the stress-form part of the viscous operator: ``mut`` for
        ``hybrid`` (`sph.equations.transpose_viscosity`), ``mu`` for ``stress``."""
        return self.pa.mut if self.morris else self.pa.mu

    def dt_bounds(self) -> dict[str, float]:
        """The bounds of eq. A.1 (before the CFL factor) from the latest evaluation; the
        viscous one is the explicit bound ``rho h^2 / mu`` whatever the treatment."""
        a2, dr, nu, _ = self._stats
        h, num = self.h, self.num
        return {
            "acoustic": h / num.c0,
            "viscous": h * h / nu if nu > 0 else math.inf,
            "force": math.sqrt(h / math.sqrt(a2)) if a2 > 0 else math.inf,
            "density": num.kappa * self._rho0_ref / dr if dr > 0 else math.inf,
        }

    def stable_dt(self) -> tuple[float, str]:
        """The eq. A.1 time step from the latest evaluation, and its active bound (the
        viscous bound only where the treatment needs it; never for a dual sub-step, whose
        viscous part is frozen)."""
        bounds = self.dt_bounds()
        if self.dual:
            bounds.pop("viscous")
        else:
            bounds["viscous"] = self.visc.dt_bound(self.h, self._stats[2])
        name = min(bounds, key=bounds.get)
        return self.num.cfl * bounds[name], name

    def advection_dt(self) -> tuple[float, str]:
        """Dual: the advection step the latest evaluation allows [s] and its active bound
        (module docstring); records the flow's part of it in ``dt_flow``."""
        a2, _, nu, v2 = self._stats
        h, num = self.h, self.num
        bounds = {
            "velocity": num.advection_cfl * h / math.sqrt(v2) if v2 > 0 else math.inf,
            # the speed sqrt(4 h |a|) of SPHinXsys' advection criterion
            "acceleration": (num.advection_cfl * 0.5 * math.sqrt(h / math.sqrt(a2))
                             if a2 > 0 else math.inf),
            "cap": num.advection_step_max * h / num.c0,
        }
        self.dt_flow = min(bounds.values())
        bounds["viscous"] = num.cfl * self.visc.dt_bound(h, nu)
        name = min(bounds, key=bounds.get)
        return bounds[name], name

    # -- one step -------------------------------------------------------------
    def advance(self, t_target: float = math.inf) -> float:
        """Take one step (an advection step with ``time_stepping: dual``), not past
        ``t_target``; returns the step taken [s]. The kernels are the hooks below
        (`_call`, `_predictor`, `_corrector`, ...), so a backend reuses this sequence,
        its counters and guards."""
        if self.dual:
            return self._advance_dual(t_target)
        num = self.num
        self.visc.choose(self)
        if num.integrator == "symplectic" and self.steps > 0:
            self.evaluate()
        dt, limit = self.stable_dt()
        if not dt >= num.dt_min:
            raise Unstable("time step collapse", self.t, -1,
                           f"dt = {dt:.3g} s below dt_min = {num.dt_min:.3g} s "
                           f"(active bound: {limit})")
        self.dt_active[limit] += 1
        self.dt_stable = dt
        dt = min(dt, t_target - self.t) if t_target - self.t > 1e-12 else dt
        t0 = time.perf_counter()
        self.visc.before_predictor(self)
        self._predictor(dt)
        self._sync()
        self.timers["integration"] += time.perf_counter() - t0
        self.evaluate()
        t0 = time.perf_counter()
        self.visc.before_corrector(self, dt)
        self._sync()
        t1 = time.perf_counter()
        self.timers["viscous solve"] += t1 - t0
        t0 = t1
        n_out = self._corrector(dt, num.shifting.enabled)
        self._sync()
        t1 = time.perf_counter()
        self.timers["integration"] += t1 - t0
        if num.shifting.enabled and num.shifting.consistent:
            self._shift_density()
        self._sync()
        self.timers["pairs"] += time.perf_counter() - t1
        if n_out:
            self._force_rebuild = True
        self.t += dt
        self.steps += 1
        self.last_dt = dt
        self.check_guards(dt)
        return dt

    @staticmethod
    def _even(step: float, left: float) -> float:
        """``step`` shortened so that whole steps fill ``left``: the last step of an
        interval is not a sliver."""
        if step >= left * (1.0 - 1e-9):
            return left
        return left / math.ceil(left / step)

    def _advance_dual(self, t_target: float) -> float:
        """One advection step of dual time stepping (module docstring)."""
        num = self.num
        if self._force_rebuild:
            # a rebuild that is due (particles left, or asked for): at the step's start,
            # with the evaluation redone on the new list, as a restart from this state
            # does (the rows' order, hence the sums', is the list's)
            self._substep_evaluate()
        Dt, limit = self.advection_dt()
        if not Dt >= num.dt_min:
            raise Unstable("time step collapse", self.t, -1,
                           f"advection step Dt = {Dt:.3g} s below dt_min = "
                           f"{num.dt_min:.3g} s (active bound: {limit})")
        self.dt_advection_active[limit] += 1
        damp = self.visc.damps_substeps
        if damp:
            pa = self._state
            self._call("start_advection", pa.n, pa.kind, pa.u, pa.w, pa.u_step, pa.w_step,
                       pa.u_damp, pa.w_damp)
            # the damping's pair weights at the step's start, frozen over its sub-steps
            # (the solve at its end makes them afresh before it reads them); the volumes
            # of this state first (a work array: a resumed run has not evaluated yet)
            t0 = time.perf_counter()
            self._call("update_volume", self.nl.n_active, pa.kind, pa.mass, pa.rho, pa.vol,
                       self.num.dp * self.num.dp)
            self._damping_pairs = self.viscous_workspace.pairs(self)
            self._sync()
            self.timers["viscous solve"] += time.perf_counter() - t0
        left = t_target - self.t
        if math.isfinite(left) and left > 1e-12 * max(1.0, abs(self.t)):
            Dt = self._even(Dt, left)
        tau = 0.0
        first = True
        while True:
            if not first and num.integrator == "symplectic":
                self._substep_evaluate()
            first = False
            dt, alimit = self.stable_dt()
            if not dt >= num.dt_min:
                raise Unstable("time step collapse", self.t + tau, -1,
                               f"dt = {dt:.3g} s below dt_min = {num.dt_min:.3g} s "
                               f"(active bound: {alimit})")
            self.dt_active[alimit] += 1
            self.dt_stable = dt
            dt = self._even(dt, Dt - tau)
            last = dt == Dt - tau
            t0 = time.perf_counter()
            self._predictor(dt)
            self._sync()
            self.timers["integration"] += time.perf_counter() - t0
            self._substep_evaluate()
            t0 = time.perf_counter()
            n_out = self._corrector(dt, num.shifting.enabled)
            self._sync()
            t1 = time.perf_counter()
            self.timers["integration"] += t1 - t0
            if damp:
                self._damp(dt)
                self._sync()
                t0, t1 = t1, time.perf_counter()
                self.timers["viscous solve"] += t1 - t0
            if num.shifting.enabled and num.shifting.consistent:
                self._shift_density()
                self._sync()
                self.timers["pairs"] += time.perf_counter() - t1
            if n_out:
                self._force_rebuild = True
            self.substeps += 1
            if last:
                break
            tau += dt
        # the end of the advection step: the flow's quantities, the viscous step, shifting
        self._pass_a()
        t0 = time.perf_counter()
        vu, vw = self.visc.end_advection(self, Dt)
        self._sync()
        t1 = time.perf_counter()
        self.timers["viscous solve"] += t1 - t0
        n_out = self._dual_finish(Dt, vu, vw)
        self._sync()
        self.timers["integration"] += time.perf_counter() - t1
        if n_out:
            self._force_rebuild = True
        self._substep_evaluate()             # the next step's first evaluation
        self.t += Dt
        self.steps += 1
        self.last_dt = Dt
        self.check_guards(Dt)
        return Dt

    # -- the step's kernels ----------------------------------------------------------
    # A backend replaces `_call`, `_state`, `_phase_arrays`, `_dt_stats`, `_sync` and
    # `viscous_workspace`, never the sequence: the same kernels with the same arguments
    # in the same order.
    _KERNELS = {f.__name__: f for f in (
        update_volume, gradient_pass, transpose_viscosity, density_gradient_pass, force_pass,
        predictor, corrector,
        shift_density, spread_shift_density, apply_shift_density, dual_finish, explicit_accel,
        clear2, viscous_damping, apply_damping, start_advection)}

    def _call(self, name: str, *args):
        """Run kernel ``name`` (its first argument is the row count)."""
        return self._KERNELS[name](*args)

    @property
    def _state(self):
        """The particle arrays the kernels read and write."""
        return self.pa

    @property
    def _phase_arrays(self):
        return self.phases

    def _dt_stats(self, n: int) -> tuple:
        pa = self.pa
        return dt_stats(n, pa.kind, pa.u, pa.w, pa.rho, pa.mu, pa.ax, pa.az, pa.drho)

    def _sync(self) -> None:
        """Wait for queued work before reading a timer (nothing to wait for here)."""

    @property
    def viscous_workspace(self):
        """The viscous solver's vectors and products (`sph.implicit.ViscousSolver`),
        made on first use."""
        if self._workspace is None:
            from .implicit import ViscousSolver
            num = self.num
            self._workspace = ViscousSolver(self.pa.n, num.implicit_tolerance,
                                            num.implicit_max_iterations,
                                            num.implicit_relative_tolerance,
                                            num.viscous_preconditioner)
        return self._workspace

    def explicit_viscous_accel(self) -> None:
        """``(avx, avz)`` = the explicit viscous acceleration of the current velocities
        (walls at their own), by the implicit operator's product (`sph.implicit`)."""
        ws, pa = self.viscous_workspace, self._state
        qu, qw = ws.product_out
        ws.pairs(self)
        ws._product(self, pa.u, pa.w, qu, qw, 1.0)
        self._call("explicit_accel", pa.n, pa.kind, pa.mass, pa.u, pa.w, qu, qw,
                   pa.avx, pa.avz)

    def _predictor(self, dt: float) -> None:
        pa, num, ph, d = self._state, self.num, self._phase_arrays, self.domain
        self._call("predictor", pa.n, pa.kind, pa.phase, pa.x, pa.z, pa.u, pa.w, pa.rho,
                   pa.p, pa.ax, pa.az, pa.drho, pa.x0, pa.z0, pa.u0, pa.w0, pa.rho_n, dt,
                   ph.rho0, num.c0, num.gamma, num.rho_min, num.rho_max,
                   d.periodic_x, d.xmin, d.lx)

    def _corrector(self, dt: float, shift: bool) -> int:
        """The corrector (with the shift or without, a dual sub-step); returns how many
        particles left through the outflow (a backend that counts them with the guards
        returns 0)."""
        pa, num, ph, d = self._state, self.num, self._phase_arrays, self.domain
        s = num.shifting
        return self._call("corrector", pa.n, pa.kind, pa.phase, pa.x, pa.z, pa.u, pa.w,
                          pa.rho, pa.p, pa.ax, pa.az, pa.drho, pa.x0, pa.z0, pa.u0, pa.w0,
                          pa.rho_n, dt, ph.rho0, num.c0, num.gamma, num.rho_min,
                          num.rho_max, d.periodic_x, d.xmin, d.lx, shift,
                          s.coefficient, s.surface_threshold, s.clamp, self.h, num.dp,
                          pa.gcx, pa.gcz, pa.divr, d.outflow_x, pa.sx, pa.sz,
                          self.tensile_r > 0.0, *self._shift_sums()) or 0

    def _shift_sums(self):
        """The sums the shift follows: the tensile-weighted ones of ``delta-plus``, else
        the plain ``grad C``."""
        pa = self._state
        return (pa.gtx, pa.gtz) if self.tensile_r > 0.0 else (pa.gcx, pa.gcz)

    def _dual_finish(self, dt: float, vu, vw) -> int:
        """`dual_finish`: the viscous step's velocity and the trapezoid's position share;
        returns how many particles left (0 where the guards count them)."""
        pa, d = self._state, self.domain
        return self._call("dual_finish", pa.n, pa.kind, pa.x, pa.z, pa.u, pa.w, vu, vw,
                          dt, d.periodic_x, d.xmin, d.lx, d.outflow_x) or 0

    def _damp(self, dt: float) -> None:
        """Dual: the sub-step damping of the change of velocity since the advection step
        began (`sph.implicit.viscous_damping`), its velocity change kept aside."""
        pa, nl = self._state, self.nl
        pj, _, _, _, _, pmf, pn = self._damping_pairs
        self._call("viscous_damping", nl.n_active, pa.kind, pa.vol, pa.mass, pj, pmf, pn,
                   dt, pa.u, pa.w, pa.u_step, pa.w_step, pa.u_tmp, pa.w_tmp)
        self._call("apply_damping", nl.n_active, pa.kind, pa.u, pa.w, pa.u_step, pa.w_step,
                   pa.u_tmp, pa.w_tmp, pa.u_damp, pa.w_damp)

    def _shift_density(self) -> None:
        """Consistent shifting: the shift's share of the density change."""
        pa, num, ph, s = self._state, self.num, self._phase_arrays, self.num.shifting
        n, nl, g = self.nl.n_active, self.nl, self.grid
        self._call("shift_density", n, pa.x, pa.z, pa.kind, pa.vol, pa.rho, pa.sx, pa.sz,
                   nl.nbr, nl.nn, self.h, g.periodic, g.lx, pa.divr, s.surface_threshold,
                   pa.drho_shift, self.tensile_r == 0.0)
        drs = pa.drho_shift
        if s.spread:
            self._call("spread_shift_density", n, pa.x, pa.z, pa.kind, pa.vol, pa.rho,
                       pa.drho_shift, pa.divr, s.surface_threshold, nl.nbr, nl.nn, self.h,
                       g.periodic, g.lx, pa.drho_spread)
            drs = pa.drho_spread
        self._call("apply_shift_density", n, pa.kind, pa.rho, drs, pa.p,
                   pa.phase, ph.rho0, num.c0, num.gamma, num.rho_min, num.rho_max)

    # -- guards ---------------------------------------------------------------
    def check_guards(self, dt) -> None:
        """Raise `Unstable` if the state is no longer physical (`sph.guards`)."""
        check_state(self.pa, self.num, self.domain, self.t)

    # -- reporting --------------------------------------------------------------
    backend = "cpu"
    device = "cpu"

    def front(self, phase: int = 0) -> float:
        """x of the frontmost live fluid particle of ``phase`` (science.md's front)."""
        pa = self.pa
        m = (pa.kind == KIND_FLUID) & (pa.phase == phase)
        return float(pa.x[m].max()) if m.any() else -math.inf

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.pa.kind == KIND_FLUID))

    @property
    def n_out(self) -> int:
        return int(np.count_nonzero(self.pa.kind == KIND_OUT))
