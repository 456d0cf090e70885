#!/usr/bin/env bash
# Cost of c0: auto against the presets' former fixed c0 = 20 m/s on a downstream segment
# (README "Sensitivity campaign"): the coarse control (h_b = 0) restarted from a dam-break
# state, T simulated seconds on one thread, the two one after the other; prints each
# run's c0, steps, wall seconds and mean CG iterations, and the ratio.
#   benchmarks/downstream_c0.sh results/coarse/dambreak-*/state.nc [T=1.0] [OUT=/tmp/c0bench]
set -euo pipefail
STATE=${1:?usage: $0 DAMBREAK_STATE.nc [T] [OUT]}
T=${2:-1.0}
OUT=${3:-/tmp/c0bench}
mkdir -p "$OUT"
for c0 in 20.0 auto; do
  cat > "$OUT/control_c0_$c0.yaml" <<YAML
name: c0-bench-$c0
preset: $(cd "$(dirname "$0")/.." && pwd)/config/presets/coarse.yaml
scene: {type: flume, x_gate: -1.26, reservoir_length: 0.4, reservoir_area: 0.05,
        bed_length: 0.3, runout_length: 0.3, bed_depth: 0.0}
phases:
  - {name: surge, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
  - {name: bed, rho0: 1000.0, tau_y: 1000.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
gravity: {g: 9.81, slope_deg: 20.0}
numerics: {c0: $c0}
time: {t_end: $T, output_interval: 0.05}
YAML
  rm -rf "$OUT/run_$c0"
  sph run "$OUT/control_c0_$c0.yaml" -o "$OUT/run_$c0" --restart-from "$STATE" \
      --threads 1 --progress none
done
python3 - "$OUT" <<'PY'
import json, sys
rec = {c: json.load(open(f"{sys.argv[1]}/run_{c}/run.json")) for c in ("20.0", "auto")}
for c, r in rec.items():
    print(f"c0 {r['sound_speed']['c0']:6.3f} m/s: {r['steps']:7d} steps (cumulative), "
          f"{r['wall_seconds']:7.1f} s wall, {r['viscous_solver']['iterations_mean']:.2f} CG "
          "iterations per step")
print(f"wall-time ratio fixed/auto: {rec['20.0']['wall_seconds'] / rec['auto']['wall_seconds']:.2f}")
PY
