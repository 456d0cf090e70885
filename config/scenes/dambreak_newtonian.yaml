# Martin & Moyce (1952) water column, a = 0.1 m wide, 2a high, 20 particles per a
# (validation.md section 3.2). Front Z = x/a against T = t sqrt(2 g / a).
name: dambreak-martin-moyce
scene: {type: dambreak, column_width: 0.1, column_height: 0.2, tank_length: 0.5, tank_height: 0.3}
phases:
  - {name: water, rho0: 1000.0, tau_y: 0.0, k: 1.0e-3, n: 1.0, mu_reg: 1.0e-3}
gravity: {g: 9.81, slope_deg: 0.0}
numerics: {dp: 0.005, c0: 19.8, artificial_viscosity: 0.1}
time: {t_end: 0.25, output_interval: 0.01}
