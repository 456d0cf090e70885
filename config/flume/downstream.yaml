# A downstream segment (science.md section 3): the surge of the dam-break segment over a
# 12 mm bed of tau_y = 98 Pa, 10 s on the segment clock:
#   sph run config/flume/downstream.yaml -o results/h12_t98 \
#       --restart-from results/dambreak/state.nc
name: downstream-h12-t98
preset: ../presets/coarse.yaml
# x_gate: the coarse preset's calibrated gate (config/calibration.tsv)
scene: {type: flume, x_gate: -1.116, bed_depth: 0.012}
phases:
  - {name: surge, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
  - {name: bed, rho0: 1000.0, tau_y: 98.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
gravity: {g: 9.81, slope_deg: 20.0}
time: {t_end: 10.0, output_interval: 0.05}
