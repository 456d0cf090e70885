# Still tank of Carbopol (validation.md section 3.3): must stay at rest, hydrostatic.
name: still-tank
scene: {type: still_tank, width: 0.1, depth: 0.05}
phases:
  - {name: carbopol, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 100.0}
gravity: {g: 9.81, slope_deg: 0.0}
numerics: {dp: 0.0025, c0: 7.0}
time: {t_end: 1.5, output_interval: 0.05}
