# HB plane Poiseuille (validation.md sections 1.2 and 1.4): plates 20 mm apart, body
# force 2 g along x (slope 90 deg), 30 particles across, cap 50 Pa s. Exact regularised
# centre speed: sph.exact.capped_poiseuille_centre_speed(0.01, 19620, 58, 35, 0.33, 50).
name: channel-hb-poiseuille
scene: {type: channel, length: 0.008, gap: 0.02}
phases:
  - {name: carbopol, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 50.0}
gravity: {g: 19.62, slope_deg: 90.0}
numerics: {dp: 6.6666667e-4, c0: 2.0}
time: {t_end: 0.3, output_interval: 0.01}
