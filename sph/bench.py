"""`sph bench`: times the stepping loop on fixed scenes (compile excluded).

Scenes (25 k particles each):

* ``pysph-dambreak``: the scene and settings of ``shared/peers/pysph_dambreak.py``
  (PySPH's dam_break_2d): 1 x 2 m water column in a 4 x 4 m tank, dx = 0.01 m, four
  wall layers, h = 1.3 dx, Tait with c0 = 62.6 m/s, artificial viscosity 0.1, no
  physical viscosity, no density diffusion, no shifting, one force evaluation per
  step (``integrator: pec``);
* ``hb-dambreak``: the same geometry with the full production step: regularised HB
  stress (Carbopol), Fourtakas density diffusion, shifting, symplectic integrator (two
  force evaluations, four neighbour passes per step).

Per scene it prints particles, steps, wall seconds, particle-steps per second, mean
neighbours (within 2h), threads, the time split between neighbour search, pair kernels
and integration, and the memory held per particle. Compare against a peer only when
both ran in one session on the same machine.
"""
from __future__ import annotations

import json
import math
import time

import numba

from .integrate import Stepper
from .options import Numerics, Shifting
from .particles import Phase, PhaseTable
from .scenes import build_scene

_GEOMETRY = {"type": "dambreak", "column_width": 1.0, "column_height": 2.0,
             "tank_length": 4.0, "tank_height": 4.0, "wall_layers": 4}
_C0 = 10.0 * math.sqrt(2.0 * 9.81 * 2.0)

SCENES = {
    "pysph-dambreak": dict(
        phases=[Phase("water", 1000.0, 0.0, 1e-3, 1.0, 1e-3)],
        numerics=dict(dp=0.01, c0=_C0, h_over_dp=1.3, artificial_viscosity=0.1,
                      viscosity="none", density_diffusion=0.0, integrator="pec",
                      shifting=Shifting(enabled=False))),
    "hb-dambreak": dict(
        phases=[Phase("carbopol", 1000.0, 58.0, 35.0, 0.33, 10.0)],
        numerics=dict(dp=0.01, c0=_C0, h_over_dp=1.3, viscosity="explicit",
                      density_diffusion=0.1, integrator="symplectic")),
}


def bench_scene(name: str, steps: int = 200, warmup: int = 20) -> dict:
    """Time ``steps`` steps of scene ``name`` after ``warmup`` untimed ones."""
    spec = SCENES[name]
    num = Numerics(**spec["numerics"], g=9.81, slope_deg=0.0)
    phases = PhaseTable(spec["phases"])
    scene = build_scene(_GEOMETRY, phases, num)
    st = Stepper(scene.particles, phases, num, scene.domain)
    for _ in range(warmup):
        st.advance()
    for k in st.timers:
        st.timers[k] = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        st.advance()
    wall = time.perf_counter() - t0
    n = st.pa.n
    mem = st.pa.nbytes() + st.nl.nbr.nbytes + st.nl.nn.nbytes + st.nl.keys.nbytes * 2
    split = {k: v / wall for k, v in st.timers.items()}
    split["other"] = max(0.0, 1.0 - sum(split.values()))
    return {
        "code": "sph", "scene": name, "particles": n, "steps": steps, "wall_s": wall,
        "particle_steps_per_s": n * steps / wall,
        "mean_neighbours": st.nl.mean_neighbours(st.pa, st.h),
        "threads": numba.get_num_threads(), "time_fraction": split,
        "bytes_per_particle": mem / n, "neighbour_builds": st.nl.builds,
        "force_evaluations_per_step": 1 if num.integrator == "pec" else 2,
    }


def run_bench(scenes=None, steps: int = 200, as_json: bool = False) -> list[dict]:
    results = []
    for name in scenes or SCENES:
        r = bench_scene(name, steps=steps)
        results.append(r)
        if as_json:
            print(json.dumps(r), flush=True)
        else:
            f = r["time_fraction"]
            print(f"{name:>15}: {r['particles']} particles, {r['steps']} steps, "
                  f"{r['wall_s']:.2f} s, {r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s, "
                  f"{r['mean_neighbours']:.1f} neighbours, {r['threads']} threads, "
                  f"{r['bytes_per_particle']:.0f} B/particle | neighbours {f['neighbours']:.0%}, "
                  f"pairs {f['pairs']:.0%}, integration {f['integration']:.0%}, "
                  f"other {f['other']:.0%}", flush=True)
    return results
