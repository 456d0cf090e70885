# Demo: a Carbopol column collapses in an open tank, at the study's viscosity cap
# (mu_reg = 1e4 Pa s, implicit viscosity; about 20 s on 2 cores).
# The main job of the README until the campaign workflow exists.
name: dambreak-hb-demo
scene: {type: dambreak, column_width: 0.1, column_height: 0.2, tank_length: 0.6, tank_height: 0.25}
phases:
  - {name: carbopol, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
gravity: {g: 9.81, slope_deg: 0.0}
numerics: {dp: 0.005, c0: 14.0}
time: {t_end: 1.0, output_interval: 0.02}
