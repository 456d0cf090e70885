"""Does the walls' hold change a disordered Herschel-Bulkley film's speed?

A research measurement (issue 17, README *Tensile clumping*, At the study's kernel
size: the walls' hold at the presets' h/dp 1.3), not part of the package. The steady
film of the validation tests (`tests/test_validation_layer.py`: 24 deg, 40 mm, 20
layers, mu_reg 25 Pa s, c0 10 m/s) with the presets' numerics (delta-plus shifting,
consistent and spread; dual time stepping with pec sub-steps at CFL 0.6), every fluid
particle moved by a uniform random offset of up to ``--jitter`` dp along x and z (z kept
at least 0.15 dp above the wall surface), run with each ``numerics.wall_hold``. Every
0.3 s it prints the surface speed against the exact capped film (`sph.exact`) of the
nominal 40 mm and of the film's own thickness ``2 mean(z)``, the lowest particle and the
first row's mean height [dp].

Measured 2026-12-24 (jitter 0.3 dp, 3 s): the hold 2 moves the surface speed by +1.9 %
at 3 s; against the exact film of its own thickness (19.39 and 19.41 dp) the error is
+0.8 % without and +2.2 % with the hold, both within the film test's 5 %; the film is
ordered again within 0.3 s (first row at 0.465 / 0.477 dp), so it cannot tell the two
apart. At the study's cap (``--mu-reg 1e4``, the campaign's) the plug keeps the jitter:
the hold adds +3.3 % to the surface speed at 20 layers and +2.1 % at 40
(``--layers 40``); against the film of its own thickness +2.6 / +1.1 % without and
+5.0 / +2.7 % with it. Usage (from the repository root; one thread is enough, 240
particles at 20 layers)::

    python benchmarks/film_jitter.py --jitter 0.3 --t-end 3 --wall-hold 0 2
    python benchmarks/film_jitter.py --jitter 0.3 --t-end 3 --wall-hold 0 2 --mu-reg 1e4 \\
        --layers 40
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import tests.test_validation_layer as tv  # noqa: E402
from sph import exact  # noqa: E402
from sph.integrate import Stepper  # noqa: E402
from sph.options import Numerics, Shifting  # noqa: E402
from sph.particles import Phase, PhaseTable  # noqa: E402
from sph.scenes import build_scene  # noqa: E402


def film_speed(hold: float, jitter: float, t_end: float, seed: int = 1,
               mu_reg: float = tv.F_MU_REG, nz: int = tv.F_NZ,
               density_diffusion: float = 0.1) -> None:
    """Run the jittered film with ``numerics.wall_hold = hold`` and print its state."""
    depth = tv.F_DEPTH
    dp = depth / nz
    law = (tv.F_SLOPE, tv.TAU_Y, tv.K, tv.N, mu_reg, tv.RHO)
    ref = exact.capped_film_surface_speed(depth, *law)
    num = Numerics(dp=dp, c0=tv.F_C0, slope_deg=tv.F_SLOPE, time_stepping="dual",
                   cfl=0.6, integrator="pec", wall_hold=hold,
                   density_diffusion=density_diffusion,
                   shifting=Shifting(enabled=True, consistent=True, scheme="delta-plus",
                                     spread=True))
    phases = PhaseTable([Phase("carbopol", tv.RHO, tv.TAU_Y, tv.K, tv.N, mu_reg)])
    scene = build_scene({"type": "layer", "length": tv.LENGTH_DP * dp, "depth": depth},
                        phases, num)
    pa = scene.particles
    fl = pa.kind == 0
    rng = np.random.default_rng(seed)
    n = int(fl.sum())
    pa.x[fl] += rng.uniform(-jitter, jitter, n) * dp
    pa.z[fl] = np.maximum(pa.z[fl] + rng.uniform(-jitter, jitter, n) * dp, 0.15 * dp)
    st = Stepper(pa, phases, num, scene.domain)
    print(f"wall_hold {hold}, jitter {jitter} dp, {nz} layers, mu_reg {mu_reg:g} Pa s, "
          f"density_diffusion {density_diffusion:g}: "
          f"exact surface speed at {depth * 1e3:g} mm {ref:.5f} m/s", flush=True)
    for t in np.arange(0.3, t_end + 1e-9, 0.3):
        tv.run_to(st, t)
        f = st.pa.kind == 0
        z = np.sort(st.pa.z[f])
        h_own = tv.layer_thickness(st)
        us = tv.surface_speed(st)
        own = exact.capped_film_surface_speed(h_own, *law)
        print(f"  t {t:4.1f} s  u_s {us:.5f} m/s  vs 40 mm {us / ref - 1:+.4f}  "
              f"2 mean z {h_own / dp:7.3f} dp  vs own {us / own - 1:+.4f}  "
              f"lowest {z[0] / dp:.3f} dp  first row {z[:tv.LENGTH_DP].mean() / dp:.3f} dp  "
              f"steps {st.steps}", flush=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--jitter", type=float, default=0.3, help="largest offset [dp]")
    p.add_argument("--t-end", type=float, default=3.0, help="[s]")
    p.add_argument("--wall-hold", type=float, nargs="+", default=[0.0, 2.0])
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--mu-reg", type=float, default=tv.F_MU_REG,
                   help="the law's cap [Pa s]; 1e4 is the study's and the campaign's")
    p.add_argument("--layers", type=int, default=tv.F_NZ, help="particles across the depth")
    p.add_argument("--density-diffusion", type=float, default=0.1, help="delta")
    a = p.parse_args()
    for hold in a.wall_hold:
        film_speed(hold, a.jitter, a.t_end, a.seed, a.mu_reg, a.layers, a.density_diffusion)


if __name__ == "__main__":
    main()
