"""Treatments of the viscous stress, behind one interface.

A treatment decides (1) whether the force pass includes the stress divergence, (2) which
bound it puts on the time step, and (3) what happens around the velocity update: the
stepper calls `before_predictor` just before the half-step predictor and
`before_corrector` just before the corrector, which may add to the accelerations.

* `ExplicitViscosity` is the reference's choice: the divergence is part of the explicit
  acceleration and the step honours the viscous bound ``rho h^2 / mu`` of science.md
  eq. A.1.
* `ImplicitViscosity` takes one backward-Euler step of the same operator at the
  corrector's state (`sph.implicit`): ``v* = v^n + dt a_exp^{n+1/2}``, then
  ``(M + dt K) v^{n+1} = M v* + dt f_w``; its acceleration ``(v^{n+1} - v*)/dt`` is added
  to the corrector's and kept (``avx, avz``) as a frozen forcing for the next
  predictor. The time step is then bound only by the acoustic, force and density terms.
  Steady states are exact: at ``v^{n+1} = v^n`` the step reduces to ``0 = a_exp +
  a_visc`` whatever ``dt``. Where the solve is not needed, it is skipped: when the
  explicit viscous bound of the latest evaluation is at least twice the other bounds
  (a low-viscosity scene), the step applies the same operator explicitly, which is
  stable there and as accurate (both are first order in time).
* `NoViscosity`: inviscid runs (artificial viscosity only).

With dual time stepping (`sph.integrate`) the treatment acts once per advection step
``Dt``, at its end (`end_advection`): the implicit one solves ``(M + Dt K) v^{n+1} = M v*
+ Dt f_w`` with ``v* = v~ - Dt a_v - d_v`` (``v~`` the sub-steps' end velocity, ``a_v`` the
prior they held fixed, ``d_v`` the sub-step damping's share), warm-started from ``v~``,
and keeps ``a_v = (v^{n+1} - v*)/Dt`` as the next step's prior; its sub-steps are damped
(``damps_substeps``);
the explicit one sets ``a_v`` to the explicit viscous acceleration of the step's end
state (the same operator, `sph.implicit.explicit_accel`) and bounds ``Dt`` by ``A_CFL rho
h^2/mu``. The implicit treatment takes that explicit path where the explicit bound is
at least twice the flow's advection bound.
"""
from __future__ import annotations

import math

import numpy as np

from .guards import Unstable
from .implicit import ViscousSolveFailed
from .particles import KIND_FLUID


class ExplicitViscosity:
    """Explicit stress divergence; viscous time-step bound ``min_i rho_i h^2 / mu_i``."""

    name = "explicit"
    in_force_pass = True
    needs_gradient = True
    damps_substeps = False    # dual: the sub-step damping (`sph.implicit.viscous_damping`)

    def dt_bound(self, h: float, max_mu_over_rho: float) -> float:
        """Viscous bound of eq. A.1 (before the CFL factor) [s]."""
        if max_mu_over_rho <= 0.0:
            return math.inf
        return h * h / max_mu_over_rho

    def choose(self, stepper) -> None:
        """Called at the start of every step, before its first force evaluation."""

    def before_predictor(self, stepper) -> None:
        """Nothing to add: the accelerations are complete."""

    def before_corrector(self, stepper, dt: float) -> None:
        """Nothing to add: the accelerations are complete."""

    # -- dual time stepping (`sph.integrate`) ------------------------------------
    def start_dual(self, stepper) -> bool:
        """Before the first advection step: the prior ``a_v`` of the initial state (the
        explicit viscous acceleration); returns True (it changed)."""
        stepper.explicit_viscous_accel()
        return True

    def end_advection(self, stepper, dt: float):
        """End of an advection step: the next prior, and the velocity the step ends with
        (unchanged: the explicit force acted within the step)."""
        stepper.explicit_viscous_accel()
        st = stepper._state
        return st.u, st.w

    def stats(self) -> dict:
        return {}


class NoViscosity(ExplicitViscosity):
    """No physical viscous stress (inviscid runs, e.g. with artificial viscosity only)."""

    name = "none"
    in_force_pass = False
    needs_gradient = False

    def dt_bound(self, h: float, max_mu_over_rho: float) -> float:
        return math.inf

    def start_dual(self, stepper) -> bool:
        """No viscous prior: ``a_v = 0`` (a restart may bring one)."""
        st = stepper._state
        stepper._call("clear2", st.n, st.avx, st.avz)
        return True

    def end_advection(self, stepper, dt: float):
        st = stepper._state
        return st.u, st.w


class ImplicitViscosity(ExplicitViscosity):
    """Backward-Euler viscous step solved by block-Jacobi PCG (see module docstring)."""

    name = "implicit"
    in_force_pass = False

    @property
    def damps_substeps(self) -> bool:
        """Dual: the sub-steps of implicit steps are damped (module docstring)."""
        return not self.in_force_pass

    def __init__(self, tolerance: float, max_iterations: int, rtol: float = 1e-3):
        self.tolerance = tolerance
        self.rtol = rtol
        self.max_iterations = max_iterations
        self.in_force_pass = False    # per step: True on explicit steps (see `choose`)
        self.explicit_steps = 0
        self.solves = 0
        self.iterations = 0
        self.max_seen = 0
        self.histogram = {}
        self.energy_stops = 0

    def dt_bound(self, h: float, max_mu_over_rho: float) -> float:
        """The explicit bound on explicit steps (``choose``), none on implicit ones."""
        if self.in_force_pass:
            return ExplicitViscosity.dt_bound(self, h, max_mu_over_rho)
        return math.inf

    def choose(self, stepper) -> None:
        """Solve (implicit step) unless the explicit viscous bound of the latest
        evaluation is at least twice the step's other bounds (module docstring)."""
        bounds = stepper.dt_bounds()
        others = min(v for k, v in bounds.items() if k != "viscous")
        self.in_force_pass = bounds["viscous"] >= 2.0 * others

    def before_predictor(self, stepper) -> None:
        """Symplectic: the evaluation at ``n`` has only the explicit forces, so add the
        last solve's viscous acceleration (with ``pec`` the reused ones include it)."""
        if self.in_force_pass:
            return
        if stepper.num.integrator == "symplectic":
            pa = stepper.pa
            pa.ax += pa.avx
            pa.az += pa.avz

    def before_corrector(self, stepper, dt: float) -> None:
        pa = stepper.pa
        if self.in_force_pass:             # an explicit step: nothing to solve
            self.explicit_steps += 1
            pa.avx[:] = 0.0
            pa.avz[:] = 0.0
            return
        vu = pa.u0 + dt * pa.ax
        vw = pa.w0 + dt * pa.az
        self._solve(stepper, vu, vw, dt, self._change(pa, dt, pa.ax, pa.az))
        pa.ax += pa.avx
        pa.az += pa.avz

    @staticmethod
    def _change(pa, dt: float, ax, az) -> float:
        """The RMS velocity change ``dt |a_exp|`` of the explicit forces [m/s]."""
        fluid = pa.kind == KIND_FLUID
        m = pa.mass[fluid]
        return dt * math.sqrt(float(np.sum(m * (ax[fluid]**2 + az[fluid]**2)))
                              / float(m.sum()))

    def _solve(self, stepper, vu, vw, dt: float, change: float, guess=None):
        """Solve from ``v* = (vu, vw)``, warm-started at ``guess`` (default ``v* + dt
        a_v``); sets ``a_v`` to the solve's acceleration and returns the solution's
        views."""
        pa = stepper.pa
        solver = stepper.viscous_workspace
        self._workspace = solver
        if guess is None:
            guess = (vu + dt * pa.avx, vw + dt * pa.avz)
        try:
            xu, xw = solver.solve(stepper, vu, vw, *guess, dt, change)
        except ViscousSolveFailed as e:
            raise Unstable("viscous solver", stepper.t, -1, str(e)) from None
        self._count(solver.last_iterations, solver.last_stop)
        fluid = pa.kind == KIND_FLUID
        pa.avx[:] = (xu - vu) / dt * fluid
        pa.avz[:] = (xw - vw) / dt * fluid
        return xu, xw

    def _count(self, it: int, stop: str = "bound") -> None:
        self.solves += 1
        self.energy_stops += stop == "energy"
        self.iterations += it
        self.max_seen = max(self.max_seen, it)
        bucket = 1 << max(it - 1, 0).bit_length() if it else 0
        self.histogram[bucket] = self.histogram.get(bucket, 0) + 1

    # -- dual time stepping (`sph.integrate`) ------------------------------------
    def _explicit_dual(self, stepper) -> bool:
        """Explicit where the explicit bound ``A_CFL rho h^2/mu`` of the step's end state
        is at least twice the flow's advection bound (module docstring)."""
        bound = stepper.num.cfl * ExplicitViscosity.dt_bound(self, stepper.h,
                                                             stepper._stats[2])
        self.in_force_pass = bound >= 2.0 * stepper.dt_flow
        return self.in_force_pass

    def start_dual(self, stepper) -> bool:
        """Before the first advection step: keep the state's prior (a restart's last
        viscous acceleration, or zero from rest) unless the first step is explicit."""
        if self._explicit_dual(stepper):
            stepper.explicit_viscous_accel()
            return True
        return False

    def end_advection(self, stepper, dt: float):
        """The viscous step of the advection step ``dt`` (module docstring); returns the
        velocity the step ends with."""
        if self._explicit_dual(stepper):
            self.explicit_steps += 1
            return ExplicitViscosity.end_advection(self, stepper, dt)
        pa = stepper.pa
        # v* takes out the viscous part of the step: the prior's and the damping's
        vu = pa.u - dt * pa.avx - pa.u_damp
        vw = pa.w - dt * pa.avz - pa.w_damp
        # the explicit forces' share of the last sub-step's acceleration (ax holds a_v)
        change = self._change(pa, dt, pa.ax - pa.avx, pa.az - pa.avz)
        return self._solve(stepper, vu, vw, dt, change, guess=(pa.u, pa.w))

    def stats(self) -> dict:
        """Solver statistics for ``run.json`` and the benchmark."""
        return {
            "solves": self.solves,
            "explicit_steps": self.explicit_steps,
            "iterations_total": self.iterations,
            "iterations_mean": self.iterations / self.solves if self.solves else 0.0,
            "iterations_max": self.max_seen,
            # [upper bound, count] per power-of-two bin of iterations per solve
            "iterations_histogram": [[k, v] for k, v in sorted(self.histogram.items())],
            "tolerance_m_per_s": self.tolerance,
            # solves stopped by the energy-norm estimate (sph.implicit.StopTest), not the bound
            "energy_stops": self.energy_stops,
            **self._preconditioner_stats(),
        }

    def _preconditioner_stats(self) -> dict:
        ws = getattr(self, "_workspace", None)
        if ws is None:
            return {}
        pc = getattr(ws, "_amg_pc", None)
        return {"preconditioner": ws.preconditioner,
                "amg_solves": int(getattr(ws, "amg_solves", 0)),
                "amg_hierarchies": int(pc.builds) if pc is not None else 0}


def make_viscosity(name: str, tolerance: float = 2e-7, max_iterations: int = 500,
                   rtol: float = 1e-3):
    """The viscosity treatment called ``name`` (``explicit``, ``implicit`` or ``none``);
    the implicit one stops its solve at a velocity error of ``min(tolerance, rtol x the
    step's velocity change)`` [m/s] (`sph.implicit`)."""
    if name == "explicit":
        return ExplicitViscosity()
    if name == "none":
        return NoViscosity()
    if name == "implicit":
        return ImplicitViscosity(tolerance, max_iterations, rtol)
    raise ValueError(f"unknown viscosity treatment {name!r}; "
                     "allowed: explicit, implicit, none")
