#!/usr/bin/env bash
# Timing of the cuda backend on one GPU (README "GPU backend"); meant to finish in well
# under 10 minutes on one H100 (not yet run: no GPU was at hand when it was written).
#
#   bash workflow/cluster/gpu_timing.sh            # writes its logs to $OUT (or /tmp/gpu_timing)
#
# Needs python3 with numba, numba-cuda and the CUDA libraries (pip install -e '.[gpu-cu13]'
# or '.[gpu-cu12]', or an image that has them), numpy, scipy, tqdm. It does not install
# the package: it runs the checkout with PYTHONPATH, so netCDF4, jsonschema, snakemake are
# not needed. Steps (each under its own time limit, so a slow one cannot eat the rest;
# the limits add up to 590 s):
#   1. versions, the GPU as numba-cuda sees it;
#   2. agreement on the GPU itself: 40 steps of a small flume (two phases, implicit
#      viscosity, consistent shifting) and of an inviscid PEC dam break on both backends,
#      the largest difference of every array over its term scale (the simulator test's
#      measure, tests/test_cuda.py: at most 5e-15 after 2-3 steps under the simulator;
#      on a GPU, over 40 steps, not measured yet: expect round-off, growing with steps);
#   3. `sph bench` on the cpu backend (all cores) and on the cuda backend: the two 25 k
#      particle dam breaks, 100 timed steps each (particle-steps/s, time split);
#   4. `sph bench --scene paper-downstream` (250 k particles, the paper preset's downstream
#      scene with a 12 mm bed) on cuda, 100 steps, and on cpu, 10 steps: particle-steps/s
#      and the projected wall time of a full 10 s paper downstream segment.
set -uo pipefail
cd "$(dirname "$0")/../.."
export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}" PYTHONUNBUFFERED=1
export NUMBA_CACHE_DIR="${NUMBA_CACHE_DIR:-/tmp/sph_numba_cache}"
OUT="${OUT:-/tmp/gpu_timing}"
mkdir -p "$OUT"
t0=$(date +%s)
step() { echo "== $1 ($(($(date +%s) - t0)) s)"; }

step "versions"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>&1 | head -3
python3 -c "import numba, numba_cuda, numpy; print('numba', numba.__version__, 'numba-cuda', numba_cuda.__version__, 'numpy', numpy.__version__)"
# (not `sph info`: it imports netCDF4, which the bench does not need)
timeout 60 python3 -c "from sph.cuda import device_name; print('cuda device:', device_name())" \
    2>&1 | tee "$OUT/info.txt"

step "agreement cpu / cuda on the GPU"
timeout 150 python3 - <<'EOF' 2>&1 | tee "$OUT/agreement.txt"
import os
import time
import numpy as np
from sph.backend import make_stepper
from sph.options import Numerics, Shifting
from sph.particles import PERSISTENT_FLOAT, Phase, PhaseTable
from sph.scenes import build_scene

cases = {
    "flume implicit": (
        [Phase("surge", 1000.0, 58.0, 35.0, 0.33, 1e4), Phase("bed", 1000.0, 98.0, 35.0, 0.33, 1e4)],
        dict(dp=0.008, c0=20.0, g=9.81, slope_deg=20.0, shifting=Shifting(consistent=True)),
        {"type": "flume", "x_gate": -0.4, "bed_length": 0.1, "runout_length": 0.1,
         "bed_depth": 0.016}),
    "dambreak pec inviscid": (
        [Phase("water", 1000.0, 0.0, 1e-3, 1.0, 1e-3)],
        dict(dp=0.005, c0=10.0, g=9.81, slope_deg=0.0, viscosity="none",
             artificial_viscosity=0.1, integrator="pec", shifting=Shifting(enabled=False)),
        {"type": "dambreak", "column_width": 0.05, "column_height": 0.1,
         "tank_length": 0.2, "tank_height": 0.15}),
}
for name, (phases, num, geom) in cases.items():
    ph, num = PhaseTable(phases), Numerics(**num)
    res = {}
    other = os.environ.get("AGREE_BACKEND", "cuda")       # cpu: a dry run of this check
    for backend in ("cpu", other):
        sc = build_scene(geom, ph, num)
        t = time.perf_counter()
        st = make_stepper(backend, sc.particles, ph, num, sc.domain)
        for _ in range(int(os.environ.get("AGREE_STEPS", "40"))):
            st.advance()
        res["a" if backend == "cpu" and not res else "b"] = (
            {k: st.pa.by_pid(k) for k in PERSISTENT_FLOAT}, st)
        print(f"{name} [{backend}: {st.device}] {st.pa.n} particles, t = {st.t:.6g} s, "
              f"builds {st.nl.builds}, {st.visc.stats().get('iterations_total', '-')} CG "
              f"iterations, {time.perf_counter() - t:.1f} s (compile included)")
    (a, sa), (b, sb) = res["a"], res["b"]
    speed = max(np.abs(a["u"]).max(), np.abs(a["w"]).max(), 1e-3)
    scale = {"x": np.abs(a["x"]).max(), "z": np.abs(a["x"]).max(), "u": speed, "w": speed,
             "rho": np.abs(a["rho"]).max(), "p": np.abs(a["p"]).max(),
             "drho": np.abs(a["rho"]).max() * speed / num.h,
             "ax": max(np.abs(a["ax"]).max(), 9.81), "az": max(np.abs(a["az"]).max(), 9.81),
             "mu": float(ph.mu_reg.max())}
    worst = max((float(np.abs(a[k] - b[k]).max() / s), k) for k, s in scale.items())
    print(f"{name}: same t {sa.t == sb.t}, same steps limits {sa.dt_active == sb.dt_active}, "
          f"largest difference {worst[0]:.2e} of the scale ({worst[1]})")
EOF

step "bench cpu (all cores)"
timeout 90 python3 -m sph bench --backend cpu --scene pysph-dambreak --scene hb-dambreak \
    --steps 100 2>&1 | tee "$OUT/bench_cpu.txt"

step "bench cuda: dam breaks and the paper downstream stretch (one process: one compile)"
timeout 200 python3 -m sph bench --backend cuda --scene pysph-dambreak --scene hb-dambreak \
    --scene paper-downstream --steps 100 --warmup 10 2>&1 | tee "$OUT/bench_cuda.txt"

step "paper downstream on cpu (10 steps, for the ratio)"
timeout 90 python3 -m sph bench --backend cpu --scene paper-downstream --steps 10 \
    --warmup 2 2>&1 | tee "$OUT/bench_cpu_paper.txt"
step "done"
