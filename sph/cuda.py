"""The ``cuda`` backend: the step of `sph.integrate.Stepper` on an NVIDIA GPU (numba-cuda).

Chosen by the run-file key ``backend: cuda`` (``sph bench --backend cuda``); needs
``pip install 'sph-entrainment[gpu]'`` (numba-cuda) and, on a GPU machine, the CUDA
toolkit libraries (``numba-cuda[cu12]`` or ``[cu13]``, see the README).

**Single source.** Nothing of the physics is written twice. Every per-particle kernel of
the CPU backend (`sph.equations.gradient_pass`, `force_pass`, `transpose_viscosity`,
`sph.implicit.visc_gradient`, `visc_apply`, `cg_direction`, `sph.integrate.predictor`,
`corrector`, `shift_density`, ..., `sph.neighbours.cell_keys`, `build_list`) is a
``for i in prange(n): BODY`` loop; `row_function` takes that loop's body from the
kernel's own source (``ast``), makes it a function ``row(i, <the kernel's arguments>)``
(a ``continue`` of the particle loop becomes ``return``) and compiles it as a CUDA
device function run by one thread per particle. The ``@formula`` functions it calls
(`sph.kernels`, `eos`, `rheology`, `walls`, `shifting`, `neighbours.min_image`) are
compiled as device functions from the same Python functions (`device_function`). The
CPU kernels are not changed by this module: a change to a formula or to a pair loop
reaches both backends. What is written here for the device only is bookkeeping: the
cell sort (counting sort: an atomic histogram, a prefix sum over cells, an atomic
scatter, then a rank by particle id within each cell, so that the slots come out in the
CPU's order, by cell then id), the reductions (fixed-order trees in shared memory: the
same sums every run), and the conjugate gradients' vector updates.

**On the device** are the whole state, the neighbour list and the viscous solver's
vectors; the step loop copies nothing but scalars back to the host: per force
evaluation the largest displacement since the list was built (1 value) and the time
step's maxima (4: ``|a|^2``, ``|Drho/Dt|``, ``mu/rho``, ``|v|^2``); per step the guard
count and the count of particles that have left (2) and, for ``stop_at_front_x``, the
front (1); per implicit solve 3 sums, per conjugate-gradient iteration 3; per list
rebuild the active count and the widest row (2). The full state comes back only when
`CudaStepper.pa` is read: at output and checkpoint times, and when a guard has tripped
(the CPU guard code then names the guard, the particle and the value, exactly as on the
CPU backend).

**Agreement.** Both backends do the same operations in float64, in the same order
within a row, on the same sorted slots and neighbour rows; they differ by the CPU's
fastmath contractions (``contract``, ``arcp``, ``afn``), the device's fused
multiply-adds and the order of the reductions' sums (tree against blocks), so at
round-off (tested under numba's CUDA simulator: `tests/test_cuda.py`).
"""
from __future__ import annotations

import math

import numpy as np

from . import equations, implicit, integrate, neighbours, particles
from .cuda_source import (
    MAXCOL,
    RC,
    TPB,
    BackendUnavailable,
    _import_cuda,
    row_kernel,
)
from .integrate import Stepper, Unstable
from .neighbours import Grid, NeighbourList
from .particles import (
    KIND_OUT,
    PERSISTENT_FLOAT,
    PERSISTENT_INT,
    STEP_FLOAT,
    WORK_FLOAT,
    Particles,
)
from .viscosity import ExplicitViscosity, ImplicitViscosity, make_viscosity


def simulated() -> bool:
    """True under numba's CUDA simulator (``NUMBA_ENABLE_CUDASIM=1``)."""
    from numba import config
    return bool(getattr(config, "ENABLE_CUDASIM", 0))


def require():
    """The ``numba.cuda`` module, or `BackendUnavailable` with the reason."""
    cuda = _import_cuda()
    try:
        ok = cuda.is_available()
    except Exception as exc:          # a broken driver or toolkit install
        raise BackendUnavailable(f"backend 'cuda': CUDA is not usable here ({exc}); "
                                 "use backend: cpu") from None
    if ok and not simulated():
        from numba import config
        # small launches (scans, the last reduction levels) are meant to be small
        config.CUDA_LOW_OCCUPANCY_WARNINGS = 0
    if not ok:
        raise BackendUnavailable(
            "backend 'cuda': no CUDA GPU found (numba.cuda.is_available() is False: no "
            "NVIDIA driver or no device on this machine); run on a GPU node or use "
            "backend: cpu")
    return cuda


def device_name() -> str:
    """The GPU's name (``numba CUDA simulator`` under the simulator)."""
    cuda = require()
    if simulated():
        return "numba CUDA simulator"
    name = cuda.get_current_device().name
    return name.decode() if isinstance(name, bytes) else str(name)


# -- device-only bookkeeping: sort, reductions, vector updates --------------------------

class _Kernels:
    """The backend's kernels, built once: the CPU kernels' rows (`row_kernel`) in
    ``row``, and the device-only kernels of `sph._cuda_kernels` as attributes."""

    def __init__(self):
        from . import _cuda_kernels
        self.row = {}
        for kern, drop in ((integrate.update_pressure, ()), (integrate.update_volume, ()),
                           (integrate.predictor, ()), (integrate.corrector, ("n_out",)),
                           (integrate.dual_finish, ("n_out",)), (integrate.clear2, ()),
                           (implicit.explicit_accel, ()), (implicit.viscous_damping, ()),
                           (implicit.apply_damping, ()), (implicit.start_advection, ()),
                           (integrate.shift_density, ()),
                           (integrate.spread_shift_density, ()),
                           (integrate.apply_shift_density, ()),
                           (equations.gradient_pass, ()), (equations.transpose_viscosity, ()),
                           (equations.density_gradient_pass, ()),
                           (equations.force_pass, ()), (implicit.visc_pairs, ()),
                           (implicit.visc_gradient, ()),
                           (implicit.visc_apply, ()), (implicit.cg_direction, ()),
                           (neighbours.cell_keys, ()), (neighbours.build_list, ()),
                           (particles.gather, ())):
            self.row[kern.py_func.__name__] = row_kernel(kern, drop)
        self.__dict__.update({k: v for k, v in vars(_cuda_kernels).items()
                              if hasattr(v, "__getitem__") and not k.startswith("_")
                              and callable(v)})


_KERNELS = None


def kernels() -> _Kernels:
    global _KERNELS
    if _KERNELS is None:
        _KERNELS = _Kernels()
    return _KERNELS


def _blocks(n: int) -> int:
    return max(1, (int(n) + TPB - 1) // TPB)


class _Arrays:
    """Named device arrays (the particle state's layout: one array per quantity)."""

    def __init__(self, **arrays):
        self.__dict__.update(arrays)


class DeviceNeighbourList:
    """`sph.neighbours.NeighbourList` on the device (same grid, radius, skin, rows)."""

    def __init__(self, st: CudaStepper, grid: Grid, n: int, radius: float, skin: float,
                 width: int):
        cuda, self.k = st.cuda, st.k
        self.st = st
        self.grid = grid
        self.radius = float(radius)
        self.skin = float(skin)
        self.keys = cuda.to_device(np.zeros(n, dtype=np.int32))
        self.tmp = cuda.to_device(np.zeros(n, dtype=np.int32))
        self.perm = cuda.to_device(np.zeros(n, dtype=np.int32))
        self.cell_start = cuda.to_device(np.zeros(grid.ncells + 2, dtype=np.int32))
        self.cursor = cuda.to_device(np.zeros(grid.ncells + 2, dtype=np.int32))
        m = grid.ncells + 2
        self.nchunks = min(1024, m)
        self.chunk = (m + self.nchunks - 1) // self.nchunks
        self.sums = cuda.to_device(np.zeros(self.nchunks, dtype=np.int64))
        self.nbr = cuda.to_device(np.zeros((n, width), dtype=np.int32))
        self.nn = cuda.to_device(np.zeros(n, dtype=np.int32))
        self.builds = 0
        self.n_active = 0

    def _keys(self, d, x, z):
        g = self.grid
        self.st.launch(self.k.row["cell_keys"], d.n, x, z, d.kind, g.x0, g.z0, g.csx, g.csz,
                       g.ncx, g.ncz, self.keys)

    def rebuild(self, d) -> None:
        """Sort the slots by (cell, id) and rebuild the rows (as `NeighbourList.rebuild`)."""
        k, g, n = self.k, self.grid, d.n
        b = _blocks(n)
        self._keys(d, d.x, d.z)
        m = g.ncells + 2
        k.fill_int[_blocks(m), TPB](m, self.cell_start, 0)
        k.histogram[b, TPB](n, self.keys, self.cell_start)
        k.scan_chunks[_blocks(self.nchunks), TPB](self.cell_start, m, self.chunk, self.sums)
        k.scan_sums[1, 1](self.sums)
        k.scan_apply[_blocks(self.nchunks), TPB](self.cell_start, m, self.chunk, self.sums)
        self.cursor.copy_to_device(self.cell_start)
        k.scatter[b, TPB](n, self.keys, self.cursor, self.tmp)
        k.rank_in_cell[b, TPB](n, self.keys, d.pid, self.cell_start, self.tmp, self.perm)
        self.st.permute(self.perm)
        self._keys(d, d.x, d.z)
        self._fill(d)
        k.copy2[b, TPB](n, d.x, d.z, d.xref, d.zref)
        self.builds += 1

    def _fill(self, d) -> None:
        g, k, n = self.grid, self.k, d.n
        cuda = self.st.cuda
        while True:
            k.fill_int[_blocks(n), TPB](n, self.nn, 0)
            self.st.launch(k.row["build_list"], n, d.x, d.z, d.kind, self.keys,
                           self.cell_start, g.ncx, g.ncz, g.periodic, g.lx, self.radius,
                           self.nbr, self.nn)
            nact = int(self.cell_start[g.ncells:g.ncells + 1].copy_to_host()[0])
            k.width_vals[_blocks(n), TPB](n, self.nn, self.st.vals)
            need = int(self.st.reduce(1, (1,))[0]) if n else 0
            if need <= self.nbr.shape[1]:
                break
            self.nbr = cuda.to_device(np.zeros((n, int(need * 1.25) + 4), dtype=np.int32))
        self.n_active = nact

    def upload(self, nl: NeighbourList) -> None:
        """Take a list built on the host (a resumed run: `NeighbourList.restore`)."""
        cuda = self.st.cuda
        self.keys = cuda.to_device(nl.keys)
        self.cell_start = cuda.to_device(nl.cell_start)
        self.nbr = cuda.to_device(nl.nbr)
        self.nn = cuda.to_device(nl.nn)
        self.n_active = nl.n_active

    def needs_rebuild(self, d) -> bool:
        g = self.grid
        k = self.k
        k.displacement_vals[_blocks(d.n), TPB](d.n, d.x, d.z, d.xref, d.zref, d.kind,
                                               g.periodic, g.lx, self.st.vals)
        d2 = self.st.reduce(1, (1,))[0]
        return d2 > (0.5 * self.skin) ** 2

    def mean_neighbours(self, pa, h: float) -> float:
        """As `NeighbourList.mean_neighbours` (copies the rows to the host)."""
        return float(neighbours._mean_within(pa.x, pa.z, pa.kind, self.nbr.copy_to_host(),
                                             self.nn.copy_to_host(), 2.0 * h,
                                             self.grid.periodic, self.grid.lx))


class CudaImplicitViscosity(ImplicitViscosity):
    """`ImplicitViscosity` with its vector work on the device (same decisions, same
    statistics for ``run.json``)."""

    def before_predictor(self, stepper) -> None:
        if self.in_force_pass:
            return
        if stepper.num.integrator == "symplectic":
            d = stepper.d
            stepper.k.iadd[_blocks(d.n), TPB](d.n, d.ax, d.az, d.avx, d.avz)

    def before_corrector(self, stepper, dt: float) -> None:
        d, k = stepper.d, stepper.k
        b = _blocks(d.n)
        if self.in_force_pass:
            self.explicit_steps += 1
            k.zero2[b, TPB](d.n, d.avx, d.avz)
            return
        s = stepper.viscous_workspace
        vu, vw = s.a.vu, s.a.vw
        k.vstar[b, TPB](d.n, d.u0, d.w0, d.ax, d.az, dt, vu, vw)
        k.solve_vals[b, TPB](d.n, d.kind, d.mass, d.ax, d.az, vu, vw, stepper.vals)
        self._device_solve(stepper, dt, None)

    def _device_solve(self, stepper, dt: float, guess):
        """`ImplicitViscosity._solve` on the device: ``v*`` in the workspace's ``vu, vw``
        and the solve's norms in the stepper's reduction rows 0-2."""
        d, k, s = stepper.d, stepper.k, stepper.viscous_workspace
        self._workspace = s
        vu, vw = s.a.vu, s.a.vw
        msum, ma2, mv2 = stepper.reduce(3, (0, 0, 0))
        change = dt * math.sqrt(ma2 / msum)
        try:
            xu, xw = s.solve(stepper, dt, change, msum, mv2, guess)
        except implicit.ViscousSolveFailed as e:
            raise Unstable("viscous solver", stepper.t, -1, str(e)) from None
        self._count(s.last_iterations, s.last_stop)
        k.visc_accel[_blocks(d.n), TPB](d.n, d.kind, xu, xw, vu, vw, dt, d.avx, d.avz,
                                       d.ax, d.az)
        return xu, xw

    def end_advection(self, stepper, dt: float):
        """`ImplicitViscosity.end_advection` on the device."""
        if self._explicit_dual(stepper):
            self.explicit_steps += 1
            return ExplicitViscosity.end_advection(self, stepper, dt)
        d, k = stepper.d, stepper.k
        b = _blocks(d.n)
        s = stepper.viscous_workspace
        vu, vw = s.a.vu, s.a.vw
        k.vstar[b, TPB](d.n, d.u, d.w, d.avx, d.avz, -dt, vu, vw)
        k.isub[b, TPB](d.n, vu, vw, d.u_damp, d.w_damp)
        k.dual_solve_vals[b, TPB](d.n, d.kind, d.mass, d.ax, d.az, d.avx, d.avz, vu, vw,
                                  stepper.vals)
        return self._device_solve(stepper, dt, (d.u, d.w))


class CudaViscousSolver:
    """`sph.implicit.ViscousSolver` on the device: the same products (the CPU kernels'
    rows), the same block-Jacobi PCG and stopping test; 3 scalars per iteration to the
    host."""

    def __init__(self, st: CudaStepper, tol: float, max_iterations: int, rtol: float):
        self.tol = float(tol)
        self.rtol = float(rtol)
        self.max_iterations = int(max_iterations)
        n = st.d.n
        names = ("vu", "vw", "xu", "xw", "bu", "bw", "ru", "rw", "pu", "pw", "qu", "qw",
                 "zu", "zw", "t00", "t01", "t10", "t11", "d00", "d01", "d11")
        self.a = _Arrays(**{k: st.cuda.to_device(np.zeros(n)) for k in names})
        self.last_iterations = 0
        self.last_error = 0.0
        self.last_tol = 0.0
        self.last_stop = "bound"
        # the option as given (auto: block-Jacobi here, the cuda backend's only one)
        self.preconditioner = st.num.viscous_preconditioner
        self.amg_solves = 0
        self._pairs = None

    @property
    def product_out(self):
        """Work vectors a caller may take a product into (`Stepper.explicit_viscous_accel`)."""
        return self.a.qu, self.a.qw


    def pairs(self, st) -> tuple:
        """`sph.implicit.ViscousSolver.pairs` on the device."""
        d, num, g, nl = st.d, st.num, st.grid, st.nl
        shape = nl.nbr.shape
        if self._pairs is None or self._pairs[0].shape != shape:
            cu = st.cuda
            self._pairs = (cu.to_device(np.zeros(shape, dtype=np.int32)),
                           *(cu.to_device(np.zeros(shape)) for _ in range(5)),
                           cu.to_device(np.zeros(shape[0], dtype=np.int32)))
        n = nl.n_active
        st.launch(st.k.row["visc_pairs"], n, n, d.x, d.z, d.kind, d.vol, d.wnx, d.wnz,
                  d.wd, nl.nbr, nl.nn, st.h, num.dp, g.periodic, g.lx, num.wall_beta_max,
                  d.mu, d.muw, d.binv, *self._pairs)
        return self._pairs

    def _product(self, st, pu, pw, out_u, out_w, dt, diag: bool = False) -> None:
        d, a = st.d, self.a
        n = st.nl.n_active
        pj, pdx, pdz, pf, pvf, pmf, pn = self._pairs
        st.launch(st.k.row["visc_gradient"], n, n, pu, pw, d.kind, d.vol, pj, pdx, pdz, pf,
                  pvf, pmf, pn, st.stress_viscosity, d.binv, st.morris, a.t00, a.t01,
                  a.t10, a.t11, diag, d.mass, d.cx, d.cz, dt, a.d00, a.d01, a.d11)
        st.launch(st.k.row["visc_apply"], n, n, pu, pw, d.kind, d.vol, d.mass, pj, pdx,
                  pdz, pf, pmf, pn, st.morris, a.t00, a.t01, a.t10, a.t11, d.cx, d.cz, dt,
                  out_u, out_w)

    def _cg_update(self, st, n, alpha):
        d, a = st.d, self.a
        st.k.cg_update[_blocks(d.n), TPB](n, d.kind, d.mass, alpha, a.xu, a.xw, a.pu, a.pw,
                                          a.ru, a.rw, a.qu, a.qw, a.d00, a.d01, a.d11,
                                          a.zu, a.zw, st.vals)
        return st.reduce(2, (0, 0))

    def solve(self, st, dt, step_change, msum, mv2, guess=None):
        """`ViscousSolver.solve` with ``v*`` in ``a.vu, a.vw`` and the first guess
        ``guess`` (default ``v* + dt av``); returns the device arrays of the solution."""
        d, nl, a, k = st.d, st.nl, self.a, st.k
        n = nl.n_active
        b = _blocks(d.n)
        self.pairs(st)
        k.rhs[b, TPB](d.n, d.kind, d.mass, a.vu, a.vw, a.bu, a.bw)
        if st.moving_walls:
            k.wall_velocity[b, TPB](d.n, d.kind, d.u, d.w, a.pu, a.pw)
            self._product(st, a.pu, a.pw, a.qu, a.qw, dt)
            k.isub[b, TPB](d.n, a.bu, a.bw, a.qu, a.qw)
        if guess is None:
            k.guess[b, TPB](d.n, d.kind, a.vu, a.vw, d.avx, d.avz, dt, a.xu, a.xw)
        else:
            k.guess[b, TPB](d.n, d.kind, guess[0], guess[1], d.avx, d.avz, 0.0, a.xu, a.xw)
        self._product(st, a.xu, a.xw, a.qu, a.qw, dt, diag=True)
        k.residual[b, TPB](d.n, a.bu, a.bw, a.qu, a.qw, a.ru, a.rw)
        k.zero2[b, TPB](d.n, a.pu, a.pw)
        rz, e2 = self._cg_update(st, n, 0.0)
        err = math.sqrt(max(e2, 0.0) / msum)
        vrms = math.sqrt(mv2 / msum)
        tol = max(min(self.tol, self.rtol * step_change), 1e-13 * vrms, 1e-300)
        self.last_tol = tol
        it = 0
        cg_dir = k.row["cg_direction"]
        st.launch(cg_dir, n, n, d.kind, 0.0, a.zu, a.zw, a.pu, a.pw)
        stop = implicit.StopTest(tol, msum)
        while not stop.done(err):
            if it >= self.max_iterations:
                self.last_iterations, self.last_error = it, err
                raise implicit.ViscousSolveFailed(
                    f"no convergence in {it} iterations: velocity error {err:.3g} m/s "
                    f"> tolerance {tol:.3g} m/s")
            self._product(st, a.pu, a.pw, a.qu, a.qw, dt)
            k.dot_vals[b, TPB](n, d.kind, a.pu, a.pw, a.qu, a.qw, st.vals)
            pq = st.reduce(1, (0,))[0]
            if not pq > 0.0:
                self.last_iterations, self.last_error = it, err
                raise implicit.ViscousSolveFailed(
                    f"breakdown (p.Ap = {pq:.3g}) after {it} iterations: the viscous "
                    "operator is not positive definite here")
            alpha = rz / pq
            stop.add(alpha, rz)
            rz_new, e2 = self._cg_update(st, n, alpha)
            err = math.sqrt(max(e2, 0.0) / msum)
            st.launch(cg_dir, n, n, d.kind, rz_new / rz if rz > 0.0 else 0.0, a.zu, a.zw,
                      a.pu, a.pw)
            rz = rz_new
            it += 1
        self.last_iterations, self.last_error, self.last_stop = it, err, stop.last
        return a.xu, a.xw


class CudaStepper(Stepper):
    """`sph.integrate.Stepper` with the state on the device (module docstring). Same
    interface: ``advance``, ``t``, ``steps``, ``timers``, ``dt_active``, ``visc``,
    ``nl.builds``; ``pa`` is a host copy, made when it is read after the state changed."""

    backend = "cuda"

    def __init__(self, pa: Particles, phases, num, domain, t: float = 0.0, steps: int = 0,
                 restored: bool = False, resume: dict | None = None):
        self.cuda = require()
        self.device = device_name()
        self.k = kernels()
        if num.viscous_preconditioner == "amg":
            raise ValueError("numerics.viscous_preconditioner: amg runs on the cpu backend "
                             "only (pyamg); the cuda backend has block-jacobi (or give "
                             "auto)")
        visc = make_viscosity(num.viscosity, num.implicit_tolerance,
                              num.implicit_max_iterations, num.implicit_relative_tolerance)
        if isinstance(visc, ImplicitViscosity):
            visc = CudaImplicitViscosity(num.implicit_tolerance, num.implicit_max_iterations,
                                         num.implicit_relative_tolerance)
        radius, skin, width = self._configure(pa, phases, num, domain, t, steps, visc,
                                              restored)
        self._nl_shape = (radius, skin, width)
        cuda = self.cuda
        self.dph = _Arrays(**{k: cuda.to_device(getattr(phases, k))
                              for k in ("rho0", "tau_y", "k", "n", "mu_reg")})
        self.d = _Arrays(n=pa.n, **{k: cuda.to_device(getattr(pa, k)) for k in
                                    PERSISTENT_FLOAT + PERSISTENT_INT + STEP_FLOAT + WORK_FLOAT})
        self._scratch_f = cuda.to_device(np.zeros(pa.n))
        self._scratch_i = cuda.to_device(np.zeros(pa.n, dtype=np.int32))
        self.vals = cuda.to_device(np.zeros((MAXCOL, pa.n)))
        self._levels = []
        m = pa.n
        while True:
            m = (m + TPB * RC - 1) // (TPB * RC)
            self._levels.append(cuda.to_device(np.zeros((MAXCOL, m))))
            if m == 1:
                break
        self._ops = {}
        self._host = pa
        self._version = 0
        self._host_version = 0
        self._n_out = int(np.count_nonzero(pa.kind == KIND_OUT))
        self.nl = DeviceNeighbourList(self, self.grid, pa.n, radius, skin, width)
        d = self.d
        self.launch(self.k.row["update_pressure"], d.n, d.n, d.kind, d.rho, d.p, d.phase,
                    self.dph.rho0, num.c0, num.gamma, num.rho_min, num.rho_max)
        self._version += 1
        self._start(restored, resume)

    def _restore(self) -> None:
        """`Stepper._restore`: the checkpoint's list, built on the host and uploaded."""
        host_nl = NeighbourList(self.grid, self._host.n, *self._nl_shape)
        host_nl.restore(self._host)
        self.nl.upload(host_nl)
        self._force_rebuild = False
        self._stats = self._dt_stats(self.nl.n_active)

    # -- device plumbing ---------------------------------------------------------------
    def launch(self, kernel, count: int, *args) -> None:
        """Run ``kernel`` on ``count`` threads (one per slot)."""
        if count > 0:
            kernel[_blocks(count), TPB](*args)

    def reduce(self, ncol: int, ops) -> list[float]:
        """The sums (op 0) or maxima (op 1) of the first ``ncol`` rows of ``vals``,
        copied to the host (``ncol`` scalars)."""
        ops = tuple(ops)
        if ops not in self._ops:
            self._ops[ops] = self.cuda.to_device(np.array(ops, dtype=np.int32))
        dops = self._ops[ops]
        src, m = self.vals, self.d.n
        for out in self._levels:
            nb = out.shape[1]
            self.k.reduce_pass[nb, TPB](src, m, ncol, dops, out)
            src, m = out, nb
        host = src.copy_to_host()
        return [float(v) for v in host[:ncol, 0]]

    def permute(self, perm) -> None:
        """`Particles.permute` on the device (the CPU's `gather` kernel's row)."""
        d = self.d
        g = self.k.row["gather"]
        for name in PERSISTENT_FLOAT + STEP_FLOAT:
            arr = getattr(d, name)
            self.launch(g, d.n, arr, perm, self._scratch_f)
            setattr(d, name, self._scratch_f)
            self._scratch_f = arr
        for name in PERSISTENT_INT:
            arr = getattr(d, name)
            self.launch(g, d.n, arr, perm, self._scratch_i)
            setattr(d, name, self._scratch_i)
            self._scratch_i = arr

    def _sync(self) -> None:
        self.cuda.synchronize()

    def _dt_stats(self, n):
        d = self.d
        self.k.stats_vals[_blocks(d.n), TPB](n, d.kind, d.u, d.w, d.rho, d.mu, d.ax, d.az,
                                             d.drho, self.vals)
        return tuple(self.reduce(4, (1, 1, 1, 1)))

    @property
    def pa(self) -> Particles:
        """The state on the host (copied from the device when it has changed)."""
        if self._host_version != self._version:
            for name in PERSISTENT_FLOAT + PERSISTENT_INT + STEP_FLOAT + WORK_FLOAT:
                setattr(self._host, name, getattr(self.d, name).copy_to_host())
            self._host_version = self._version
        return self._host

    @property
    def stress_viscosity(self):
        return self.d.mut if self.morris else self.d.mu

    def _upload(self, names) -> None:
        """Copy the host arrays ``names`` (changed on the host copy) to the device."""
        host = self.pa
        for name in names:
            getattr(self.d, name).copy_to_device(getattr(host, name))

    @property
    def viscous_workspace(self):
        """`CudaViscousSolver`, made on first use."""
        if self._workspace is None:
            num = self.num
            self._workspace = CudaViscousSolver(self, num.implicit_tolerance,
                                                num.implicit_max_iterations,
                                                num.implicit_relative_tolerance)
        return self._workspace

    # -- the step: `Stepper.evaluate` and `Stepper.advance` with these hooks ----------
    def _call(self, name: str, *args) -> None:
        """Launch the device row of the CPU kernel ``name``, one thread per row."""
        self.launch(self.k.row[name], args[0], *args)
        self._version += 1

    @property
    def _state(self):
        return self.d

    @property
    def _phase_arrays(self):
        return self.dph

    def advance(self, t_target: float = math.inf) -> float:
        self._version += 1
        return super().advance(t_target)

    # -- guards ------------------------------------------------------------------------
    def check_guards(self, dt) -> None:
        """The guards of `Stepper.check_guards`: flagged on the device (2 scalars to the
        host; the count of particles that have left comes with them), located and
        reported by the CPU code on a host copy when one trips."""
        d, num, dm = self.d, self.num, self.domain
        self.k.guard_vals[_blocks(d.n), TPB](
            d.n, d.kind, d.x, d.z, d.u, d.w, d.rho, d.wall_s, num.rho_min, num.rho_max,
            -0.5 * num.dp, dm.xmin, dm.xmax, dm.zmin, dm.zmax, dm.periodic_x, self.vals)
        bad, gone = self.reduce(2, (0, 0))
        if int(gone) != self._n_out:
            self._n_out = int(gone)
            self._force_rebuild = True
        if bad > 0:
            Stepper.check_guards(self, dt)

    # -- reporting ---------------------------------------------------------------------
    def front(self, phase: int = 0) -> float:
        """x of the frontmost live fluid particle of ``phase`` (1 scalar to the host)."""
        d = self.d
        self.k.front_vals[_blocks(d.n), TPB](d.n, d.kind, d.phase, d.x, phase, self.vals)
        return self.reduce(1, (1,))[0]

    @property
    def n_fluid(self) -> int:
        d = self.d
        self.k.count_vals[_blocks(d.n), TPB](d.n, d.kind, self.vals)
        return int(self.reduce(2, (0, 0))[0])

    @property
    def n_out(self) -> int:
        d = self.d
        self.k.count_vals[_blocks(d.n), TPB](d.n, d.kind, self.vals)
        return int(self.reduce(2, (0, 0))[1])
