"""Run by `tests/test_cuda.py` in a subprocess under numba's CUDA simulator:

    NUMBA_ENABLE_CUDASIM=1 python -m tests._cuda_sim OUT.json CASE [CASE ...]

steps each case on both backends and writes, per case, the largest difference of every
persistent array (by particle id) and the counters of both runs; with ``run`` it also
runs `sph.simulation.run_simulation` on the cuda backend. Every kernel launch's argument
types are recorded (``signatures``, a pickle next to OUT.json) for the PTX compile check.
"""
import json
import os
import pickle
import sys
import tempfile

os.environ.setdefault("NUMBA_ENABLE_CUDASIM", "1")
# the simulator runs each GPU thread as a Python thread: switch between them often
sys.setswitchinterval(0.001)

import numba  # noqa: E402
import numpy as np  # noqa: E402
from numba.cuda.simulator import kernel as _sim  # noqa: E402

from sph.backend import make_stepper  # noqa: E402
from sph.config import Run, validate  # noqa: E402
from sph.particles import PERSISTENT_FLOAT, PERSISTENT_INT  # noqa: E402
from sph.scenes import build_scene  # noqa: E402

SIGNATURES = {}
_call = _sim.FakeCUDAKernel.__call__


def _recording_call(self, *args):
    if not self._device:
        sig = tuple(numba.typeof(getattr(a, "_ary", a)) for a in args)
        SIGNATURES.setdefault(self.fn.__name__, set()).add(sig)
    return _call(self, *args)


_sim.FakeCUDAKernel.__call__ = _recording_call

SURGE = {"name": "surge", "tau_y": 58.0, "k": 35.0, "n": 0.33, "mu_reg": 1e4}
BED = {"name": "bed", "tau_y": 98.0, "k": 35.0, "n": 0.33, "mu_reg": 1e4}
DP = 0.02
# a small flume (182 particles at dp = 20 mm): reservoir, gate, a bed recess two
# particles deep, walls, outflow; two phases
FLUME = {"type": "flume", "x_gate": -0.3, "reservoir_length": 0.15,
         "reservoir_area": 0.01, "bed_length": 0.1, "runout_length": 0.1,
         "bed_depth": 2 * DP}


def flume(steps, **numerics):
    return {"scene": dict(FLUME), "phases": [dict(SURGE), dict(BED)],
            "gravity": {"g": 9.81, "slope_deg": 20.0},
            "numerics": {"dp": DP, "c0": 20.0, **numerics},
            "time": {"t_end": 1.0}}, steps


CASES = {
    # the production step: implicit viscosity (hybrid operator), consistent shifting,
    # density diffusion, symplectic, acoustic time stepping
    "flume": flume(2, shifting={"consistent": True}, time_stepping="acoustic"),
    # dual time stepping (advection steps of up to 2 h/c0: 10 sub-steps, cheap under the
    # simulator): sub-step damping, the viscous step of an advection step; the
    # consistent density change spread over the kernel (the acoustic case has it raw);
    # the walls' hold (the paper preset's); Antuono's density diffusion (its gradient pass)
    "flume-dual": flume(2, shifting={"consistent": True, "spread": True},
                        time_stepping="dual", advection_step_max=2.0, wall_hold=2.0,
                        density_diffusion_scheme="antuono"),
    "flume-explicit-stress": flume(3, viscosity="explicit", viscous_operator="stress",
                                   time_stepping="acoustic"),
    # delta-plus shifting: the tensile-weighted sums of both passes, the tangential shift
    "flume-dual-delta-plus": flume(2, shifting={"scheme": "delta-plus"}, time_stepping="dual",
                                   advection_step_max=2.0),
    "flume-dual-explicit": flume(2, viscosity="explicit", time_stepping="dual",
                                 advection_step_max=2.0),
    "flume-pec-inviscid": flume(3, viscosity="none", artificial_viscosity=0.1,
                                integrator="pec", shifting={"enabled": False},
                                time_stepping="acoustic"),
    # periodic along x with a moving plate (Couette): the wall-velocity right-hand side
    "channel": ({"scene": {"type": "channel", "length": 0.06, "gap": 0.04,
                           "plate_velocity": 0.05},
                 "phases": [dict(SURGE, mu_reg=50.0)],
                 "gravity": {"g": 19.62, "slope_deg": 90.0},
                 "numerics": {"dp": 0.005, "c0": 2.0, "time_stepping": "acoustic"},
                 "time": {"t_end": 1.0}}, 3),
}


def compare(name):
    cfg, steps = CASES[name]
    out = {"steps": steps}
    arrays = {}
    for backend in ("cpu", "cuda"):
        c = validate(dict(cfg, backend=backend))
        run = Run.from_config(c)
        sc = build_scene(c["scene"], run.phases, run.numerics)
        st = make_stepper(c["backend"], sc.particles, run.phases, run.numerics, sc.domain)
        for _ in range(steps):
            st.advance()
        pa = st.pa
        arrays[backend] = {k: pa.by_pid(k) for k in PERSISTENT_FLOAT + PERSISTENT_INT}
        out[backend] = {"t": st.t, "steps": st.steps, "builds": st.nl.builds,
                        "dt_active": st.dt_active, "substeps": st.substeps,
                        "dt_advection_active": st.dt_advection_active,
                        "viscous": st.visc.stats(),
                        "particles": int(pa.n), "n_fluid": st.n_fluid, "n_out": st.n_out,
                        "front": st.front(), "device": st.device}
    a, b = arrays["cpu"], arrays["cuda"]
    out["max_abs_diff"] = {k: float(np.abs(a[k] - b[k]).max()) for k in a}
    out["max_abs"] = {k: float(np.abs(a[k]).max()) for k in a}
    out["scale"] = scales(a, run)
    return out


def scales(a, run):
    """The size of one term of the sums that make each array (what round-off is
    relative to; an array's own maximum is not, where its terms cancel: the density
    rate of a nearly incompressible flow, the stresses of a plug)."""
    num, ph = run.numerics, run.phases
    big = lambda *names: max(float(np.abs(a[k]).max()) for k in names)  # noqa: E731
    length = big("x", "z")
    speed = max(big("u", "w"), 1e-3)
    gdot = speed / num.h
    accel = max(big("ax", "az"), float(np.hypot(*num.gravity)))
    stress = float(ph.mu_reg.max()) * gdot
    rho = big("rho")
    cls = {"x": length, "z": length, "x0": length, "z0": length, "wnx": 1.0, "wnz": 1.0,
           "wd": num.dp, "u": speed, "w": speed, "u0": speed, "w0": speed,
           "rho": rho, "rho_n": rho, "mass": big("mass"),
           "p": num.c0 ** 2 * rho / num.gamma + big("p"),     # B: p = B (x^7 - 1)
           "drho": rho * gdot, "ax": accel, "az": accel, "avx": accel, "avz": accel,
           "txx": stress, "txz": stress, "tzz": stress, "gdot": gdot,
           "mu": float(ph.mu_reg.max()), "muw": float(ph.mu_reg.max()), "binv": 1.0,
           "kind": 1.0, "phase": 1.0, "pid": 1.0}
    return {k: cls[k] for k in a}


def resume_and_guard():
    """A stepper restored from another's state (a checkpoint's: slots in list order) goes
    on bitwise as the original; a density out of range trips the CPU guard's message."""
    from sph.integrate import Unstable
    from sph.particles import WORK_FLOAT, Particles
    cfg, _ = CASES["flume"]
    c = validate(dict(cfg, backend="cuda"))
    run = Run.from_config(c)
    sc = build_scene(c["scene"], run.phases, run.numerics)
    st = make_stepper("cuda", sc.particles, run.phases, run.numerics, sc.domain)
    st.advance()
    saved = Particles(st.pa.n)
    for k in PERSISTENT_FLOAT + PERSISTENT_INT + WORK_FLOAT:
        getattr(saved, k)[:] = getattr(st.pa, k)
    again = make_stepper("cuda", saved, run.phases, run.numerics, sc.domain, t=st.t,
                         steps=st.steps, restored=True)
    st.advance()
    again.advance()
    out = {"bitwise": all(np.array_equal(st.pa.by_pid(k), again.pa.by_pid(k))
                          for k in PERSISTENT_FLOAT)}
    # the same for dual time stepping, with the stepper's resume attributes
    cd, _ = CASES["flume-dual"]
    cd = validate(dict(cd, backend="cuda"))
    rd = Run.from_config(cd)
    sd = build_scene(cd["scene"], rd.phases, rd.numerics)
    du = make_stepper("cuda", sd.particles, rd.phases, rd.numerics, sd.domain)
    du.advance()
    saved = Particles(du.pa.n)
    for k in PERSISTENT_FLOAT + PERSISTENT_INT + WORK_FLOAT:
        getattr(saved, k)[:] = getattr(du.pa, k)
    again = make_stepper("cuda", saved, rd.phases, rd.numerics, sd.domain, t=du.t,
                         steps=du.steps, restored=True, resume=du.resume_attrs())
    du.advance()
    again.advance()
    out["bitwise_dual"] = all(np.array_equal(du.pa.by_pid(k), again.pa.by_pid(k))
                              for k in PERSISTENT_FLOAT)
    rho = st.d.rho.copy_to_host()
    i = int(np.flatnonzero(st.pa.kind == 0)[0])
    rho[i] = 4000.0
    st.d.rho.copy_to_device(rho)
    st._version += 1
    try:
        st.check_guards(st.last_dt)
        out["guard"] = None
    except Unstable as e:
        out["guard"] = {"guard": e.guard, "particle": e.particle,
                        "expected_particle": int(st.pa.pid[i]), "message": str(e)}
    return out


def run_file(outdir):
    """`run_simulation` on the cuda backend: three frames of a few steps each."""
    from sph.simulation import run_simulation
    cfg, _ = CASES["flume"]
    cfg = validate(dict(cfg, backend="cuda",
                        time={"t_end": 5e-4, "output_interval": 2.5e-4}))
    rec = run_simulation(cfg, outdir, progress="none")
    return {k: rec[k] for k in ("status", "backend", "device", "steps",
                                "dt_active_limit_counts", "timers_seconds",
                                "viscous_solver", "neighbour_builds",
                                "particles_left_domain")}


def main(argv):
    path, cases = argv[0], argv[1:]
    result = {}
    for name in cases:
        if name == "run":
            with tempfile.TemporaryDirectory() as d:
                result["run"] = run_file(d)
        elif name == "resume-guard":
            result[name] = resume_and_guard()
        else:
            result[name] = compare(name)
    with open(path, "w") as f:
        json.dump(result, f, indent=1)
    with open(path + ".signatures.pkl", "wb") as f:
        pickle.dump(SIGNATURES, f)


if __name__ == "__main__":
    main(sys.argv[1:])
