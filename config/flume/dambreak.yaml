# The dam-break segment (science.md section 3): from the gate opening until the surge
# front is 83 mm upstream of the bed. Run once; every downstream segment restarts from
# its state.nc:  sph run config/flume/dambreak.yaml -o results/dambreak
name: dambreak-segment
preset: ../presets/coarse.yaml
# x_gate: the coarse preset's calibrated gate (config/calibration.tsv)
scene: {type: flume, x_gate: -1.116, bed_depth: 0.0}
phases:
  - {name: surge, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
gravity: {g: 9.81, slope_deg: 20.0}
time: {t_end: 5.0, output_interval: 0.05, stop_at_front_x: -0.083}
