# Yield test (validation.md section 2.1): the same layer with G_s = 0.8 (21.6 mm) flows.
name: layer-flowing-Gs0.8
scene: {type: layer, length: 0.02, depth: 0.021613}
phases:
  - {name: carbopol, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 100.0}
gravity: {g: 9.81, slope_deg: 20.0}
numerics: {dp: 1.0e-3, c0: 5.0}
time: {t_end: 0.5, output_interval: 0.01}
