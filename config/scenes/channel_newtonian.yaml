# Transient Newtonian Poiseuille (Morris, Fox & Zhu 1997; validation.md section 1.5):
# L = 1 mm, nu = 1e-6 m2/s, F = 1e-4 m/s2, 20 particles across.
name: channel-morris-poiseuille
scene: {type: channel, length: 5.0e-4, gap: 1.0e-3}
phases:
  - {name: water, rho0: 1000.0, tau_y: 0.0, k: 1.0e-3, n: 1.0, mu_reg: 1.0e-3}
gravity: {g: 1.0e-4, slope_deg: 90.0}
numerics: {dp: 5.0e-5, c0: 1.25e-3, density_diffusion: 0.0}
time: {t_end: 0.5, output_interval: 0.01}
