# HB film down a 24 deg incline, 40 mm deep (validation.md sections 1.1 and 1.4),
# periodic, no-slip floor, free surface, 20 particles across the depth, at the study's
# cap mu_reg = 1e4 Pa s (implicit viscosity, the default).
name: film-hb
scene: {type: layer, length: 0.04, depth: 0.04}
phases:
  - {name: carbopol, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
gravity: {g: 9.81, slope_deg: 24.0}
numerics: {dp: 0.002, c0: 10.0}
time: {t_end: 1.0, output_interval: 0.02}
