"""Time stepping: symplectic predictor-corrector, variable time step, stability guards.

Symplectic scheme (the reference's, reference-implementation.md section 6), per step:
forces at ``n``; ``x^{n+1/2} = x^n + dt/2 v^n``, ``v^{n+1/2} = v^n + dt/2 a^n``,
``rho^{n+1/2} = rho^n + dt/2 Drho^n``; forces at ``n + 1/2``;
``v^{n+1} = v^n + dt a^{n+1/2}``, ``x^{n+1} = x^n + dt/2 (v^n + v^{n+1}) + shift``,
``rho^{n+1} = rho^n (2 - eps)/(2 + eps)`` with ``eps = -dt Drho^{n+1/2}/rho^{n+1/2}``.
``integrator: pec`` reuses the accelerations of the previous half-step in the predictor,
so each step costs one force evaluation (PySPH's PEC scheme; used by the peer benchmark).

Time step (science.md eq. A.1), over fluid particles:
``dt = A_CFL min[h/c0, rho h^2/mu (explicit viscosity only), sqrt(h/|a|), kappa rho0/|Drho/Dt|]``.
The active bound is counted per step and reported.

Guards run on the Python side after every step (NaN checks inside fastmath kernels are
unreliable): non-finite state, density outside ``[rho_min, rho_max]``, a particle more
than ``dp/2`` behind a wall surface (through the wall), a particle outside the domain,
and a time step below ``dt_min``. A tripped guard raises `Unstable`, naming the guard,
the time and the particle id; the stepper keeps the state as it was then. (The wall
distance comes from pass A, which an inviscid run without shifting skips: there the
wall guard is off and only the domain box catches a particle that leaves.)
"""
from __future__ import annotations

import math
import time

import numpy as np
from numba import prange

from ._jit import kernel
from .eos import tait_pressure
from .equations import force_pass, gradient_pass, transpose_viscosity
from .kernels import wendland_f
from .neighbours import Grid, NeighbourList, min_image
from .options import Domain, Numerics
from .particles import KIND_FLUID, KIND_OUT, KIND_WALL, Particles, PhaseTable
from .shifting import shift_displacement
from .viscosity import make_viscosity

DT_LIMITS = ("acoustic", "viscous", "force", "density")


class Unstable(RuntimeError):
    """A stability guard tripped: ``guard`` (name), ``time`` [s], ``particle`` (id)."""

    def __init__(self, guard: str, time: float, particle: int, detail: str):
        self.guard = guard
        self.time = time
        self.particle = particle
        self.detail = detail
        super().__init__(f"{guard} at t = {time:.6g} s (particle {particle}): {detail}")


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
              shift_on, coef, tfs, clamp, h, dp, gcx, gcz, divr, outflow_x, shx, shz):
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
            sx, sz = shift_displacement(gcx[i], gcz[i], divr[i], speed, dt, h, dp,
                                        coef, tfs, clamp)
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
                  out):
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
        # free-surface particles (kernel truncated, not shifted themselves) keep their
        # density, as their shift does: the same switch and ramp as the shift
        out[i] = rho[i] * acc * min(max((divr[i] - tfs) / (2.0 - tfs), 0.0), 1.0)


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


class Stepper:
    """Advances a particle state in time; owns the neighbour list and the timers."""

    def __init__(self, pa: Particles, phases: PhaseTable, num: Numerics, domain: Domain,
                 t: float = 0.0, steps: int = 0, restored: bool = False):
        """``restored``: ``pa`` comes from a checkpoint (slots in list order, ``xref``,
        forces and rates of the last evaluation included), so the run continues exactly
        as if it had not been interrupted."""
        self.pa = pa
        radius, skin, width = self._configure(
            pa, phases, num, domain, t, steps,
            make_viscosity(num.viscosity, num.implicit_tolerance,
                           num.implicit_max_iterations, num.implicit_relative_tolerance))
        self.nl = NeighbourList(self.grid, pa.n, radius, skin, width)
        update_pressure(pa.n, pa.kind, pa.rho, pa.p, pa.phase, phases.rho0, num.c0,
                        num.gamma, num.rho_min, num.rho_max)
        self._start(restored)

    def _configure(self, pa, phases, num, domain, t, steps, visc) -> tuple[float, float, int]:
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
        # lattice normalisation range (sph.equations); 1 = off
        self.bn_lo, self.bn_hi = (0.97, 1.03) if num.lattice_normalisation else (1.0, 1.0)
        pa.binv[:] = 1.0
        if num.integrator not in ("symplectic", "pec"):
            raise ValueError(f"unknown integrator {num.integrator!r}")
        self.t = float(t)
        self.steps = int(steps)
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
        self.last_dt = 0.0
        self.dt_stable = 0.0
        self._force_rebuild = True
        wall = pa.kind == KIND_WALL
        self.moving_walls = bool(np.any(pa.u[wall] != 0.0) or np.any(pa.w[wall] != 0.0))
        self._rho0_ref = float(phases.rho0.min())
        return radius, skin, width

    def _start(self, restored: bool) -> None:
        """The first evaluation (or, from a checkpoint, the saved one) and the guards."""
        if restored:
            self._restore()
        else:
            self.evaluate()
            mode = self.visc.in_force_pass
            self.visc.choose(self)
            if self.visc.in_force_pass != mode:    # the first step is an explicit one
                self.evaluate()
        self.check_guards(dt=None)

    def _restore(self) -> None:
        """Continue a checkpoint: its neighbour list and the rates it saved."""
        pa = self.pa
        self.nl.restore(pa)
        self._force_rebuild = False
        self._stats = self._dt_stats(self.nl.n_active)

    # -- forces ---------------------------------------------------------------
    def evaluate(self) -> None:
        """Both passes at the current state (rebuilding the list when needed)."""
        pa, num, ph, call = self._state, self.num, self._phase_arrays, self._call
        t0 = time.perf_counter()
        if self._force_rebuild or self.nl.needs_rebuild(pa):
            self.nl.rebuild(pa)
            self._force_rebuild = False
        self._sync()
        t1 = time.perf_counter()
        n, nl, g = self.nl.n_active, self.nl, self.grid
        call("update_volume", n, pa.kind, pa.mass, pa.rho, pa.vol, num.dp * num.dp)
        call("gradient_pass", n, pa.x, pa.z, pa.u, pa.w, pa.rho, pa.p, pa.vol, pa.kind,
             pa.phase, pa.wnx, pa.wnz, pa.wd, nl.nbr, nl.nn, self.h, num.dp,
             g.periodic, g.lx, self.gx, self.gz, num.wall_beta_max,
             ph.tau_y, ph.k, ph.n, ph.mu_reg,
             pa.txx, pa.txz, pa.tzz, pa.gdot, pa.mu, pa.cx, pa.cz,
             pa.gcx, pa.gcz, pa.divr, pa.wall_s, pa.qxx, pa.qxz, pa.qzx, pa.qzz,
             pa.binv, pa.muw, self.bn_lo, self.bn_hi, self.fluid_rows)
        if self.morris:
            if self.fluid_rows:
                call("transpose_viscosity", n, pa.x, pa.z, pa.kind, pa.mu, nl.nbr, nl.nn,
                     self.h, g.periodic, g.lx, pa.mut, pa.qxx, pa.qxz, pa.qzx, pa.qzz)
            s = (pa.qxx, pa.qxz, pa.qzx, pa.qzz)
        else:
            s = (pa.txx, pa.txz, pa.txz, pa.tzz)
        call("force_pass", n, pa.x, pa.z, pa.u, pa.w, pa.rho, pa.p, pa.vol, pa.kind,
             pa.phase, pa.wnx, pa.wnz, pa.wd, nl.nbr, nl.nn, self.h, num.dp,
             g.periodic, g.lx, self.gx, self.gz, num.c0, num.gamma,
             num.density_diffusion, num.artificial_viscosity,
             self.visc.in_force_pass, self.morris, num.wall_beta_max, ph.rho0,
             pa.mu, pa.muw, pa.binv, *s, pa.cx, pa.cz, pa.ax, pa.az, pa.drho)
        self._stats = self._dt_stats(n)
        t2 = time.perf_counter()
        self.timers["neighbours"] += t1 - t0
        self.timers["pairs"] += t2 - t1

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
        viscous bound only where the treatment needs it)."""
        bounds = self.dt_bounds()
        bounds["viscous"] = self.visc.dt_bound(self.h, self._stats[2])
        name = min(bounds, key=bounds.get)
        return self.num.cfl * bounds[name], name

    # -- one step -------------------------------------------------------------
    def advance(self, t_target: float = math.inf) -> float:
        """Take one step (not past ``t_target``); returns the step taken [s]. The
        kernels are the hooks below (`_predictor`, `_corrector`, `_shift_density`), so a
        backend reuses this sequence, its counters and guards."""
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
        n_out = self._corrector(dt)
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

    # -- the step's kernels ----------------------------------------------------------
    # A backend replaces `_call`, `_state`, `_phase_arrays`, `_dt_stats` and `_sync`,
    # never the sequence: the same kernels with the same arguments in the same order.
    _KERNELS = {f.__name__: f for f in (
        update_volume, gradient_pass, transpose_viscosity, force_pass, predictor, corrector,
        shift_density, apply_shift_density)}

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

    def _predictor(self, dt: float) -> None:
        pa, num, ph, d = self._state, self.num, self._phase_arrays, self.domain
        self._call("predictor", pa.n, pa.kind, pa.phase, pa.x, pa.z, pa.u, pa.w, pa.rho,
                   pa.p, pa.ax, pa.az, pa.drho, pa.x0, pa.z0, pa.u0, pa.w0, pa.rho_n, dt,
                   ph.rho0, num.c0, num.gamma, num.rho_min, num.rho_max,
                   d.periodic_x, d.xmin, d.lx)

    def _corrector(self, dt: float) -> int:
        """The corrector; returns how many particles left through the outflow (a
        backend that counts them with the guards returns 0)."""
        pa, num, ph, d = self._state, self.num, self._phase_arrays, self.domain
        s = num.shifting
        return self._call("corrector", pa.n, pa.kind, pa.phase, pa.x, pa.z, pa.u, pa.w,
                          pa.rho, pa.p, pa.ax, pa.az, pa.drho, pa.x0, pa.z0, pa.u0, pa.w0,
                          pa.rho_n, dt, ph.rho0, num.c0, num.gamma, num.rho_min,
                          num.rho_max, d.periodic_x, d.xmin, d.lx, s.enabled,
                          s.coefficient, s.surface_threshold, s.clamp, self.h, num.dp,
                          pa.gcx, pa.gcz, pa.divr, d.outflow_x, pa.sx, pa.sz) or 0

    def _shift_density(self) -> None:
        """Consistent shifting: the shift's share of the density change."""
        pa, num, ph, s = self._state, self.num, self._phase_arrays, self.num.shifting
        n, nl, g = self.nl.n_active, self.nl, self.grid
        self._call("shift_density", n, pa.x, pa.z, pa.kind, pa.vol, pa.rho, pa.sx, pa.sz,
                   nl.nbr, nl.nn, self.h, g.periodic, g.lx, pa.divr, s.surface_threshold,
                   pa.drho_shift)
        self._call("apply_shift_density", n, pa.kind, pa.rho, pa.drho_shift, pa.p,
                   pa.phase, ph.rho0, num.c0, num.gamma, num.rho_min, num.rho_max)

    # -- guards ---------------------------------------------------------------
    def check_guards(self, dt) -> None:
        """Raise `Unstable` if the state is no longer physical (see module docstring).

        Cheap whole-array reductions first (wall particles always pass them: they are
        finite, at rest density and inside the box); only a failed reduction pays for
        locating the particle.
        """
        pa, num, d = self.pa, self.num, self.domain

        def first(bad):
            idx = np.flatnonzero(bad & (pa.kind == KIND_FLUID))
            return (int(idx[0]), int(pa.pid[idx[0]])) if idx.size else (None, -1)

        for name in ("x", "z", "u", "w", "rho"):
            a = getattr(pa, name)
            if not np.isfinite(a.sum()):
                _, pid = first(~np.isfinite(a))
                raise Unstable("non-finite state", self.t, pid, f"{name} is NaN or inf")
        if pa.rho.min() < num.rho_min or pa.rho.max() > num.rho_max:
            k, pid = first((pa.rho < num.rho_min) | (pa.rho > num.rho_max))
            if k is not None:
                raise Unstable("density out of range", self.t, pid,
                               f"rho = {pa.rho[k]:.6g} kg/m3 outside "
                               f"[{num.rho_min:g}, {num.rho_max:g}]")
        if pa.wall_s.min() < -0.5 * num.dp:
            k, pid = first(pa.wall_s < -0.5 * num.dp)
            if k is not None:
                raise Unstable("particle through a wall", self.t, pid,
                               f"{-pa.wall_s[k] / num.dp:.2f} dp behind the wall surface")
        out = pa.z.min() < d.zmin or pa.z.max() > d.zmax
        if not d.periodic_x:
            out = out or pa.x.min() < d.xmin or pa.x.max() > d.xmax
        if out:
            bad = (pa.z < d.zmin) | (pa.z > d.zmax)
            if not d.periodic_x:
                bad |= (pa.x < d.xmin) | (pa.x > d.xmax)
            k, pid = first(bad)
            if k is not None:
                raise Unstable("particle escaped the domain", self.t, pid,
                               f"at (x, z) = ({pa.x[k]:.4g}, {pa.z[k]:.4g}) m")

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
