# Yield test (validation.md section 2.1): Carbopol layer on a 20 deg slope with
# G_s = 1.5 (depth h_s / 1.5 = 11.5 mm) must not flow: speed at most the creep speed
# rho g sin(theta) h^2 / (2 mu_reg) of the capped law.
name: layer-static-Gs1.5
scene: {type: layer, length: 0.02, depth: 0.011527}
phases:
  - {name: carbopol, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 100.0}
gravity: {g: 9.81, slope_deg: 20.0}
numerics: {dp: 5.0e-4, c0: 5.0}
time: {t_end: 0.2, output_interval: 0.01}
