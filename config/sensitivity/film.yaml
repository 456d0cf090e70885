# The sensitivity campaign's exact-solution scene: the steady capped-HB film of
# validation.md sections 1.1/1.4 (tests/test_validation_layer.py), the campaign's surge
# material on a 24 deg slope, 40 mm deep, periodic along the slope, 1.2 s from rest
# (the surface speed is within 1 % of steady after about 1 s). Errors are against
# sph.exact.capped_film_profile, exact for any cap. Each row of
# config/plans/sensitivity_film.tsv overrides the same numerics as the main plan, and the
# periodic length is 12 dp (workflow/rules/sensitivity.smk).
name: sensitivity-film
scene: {type: layer, length: 0.024, depth: 0.040}
phases:
  - {name: surge, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
gravity: {g: 9.81, slope_deg: 24.0}
numerics: {dp: 0.002, c0: 10.0, h_over_dp: 1.3, cfl: 0.2, viscosity: implicit,
           density_diffusion: 0.1, shifting: {enabled: false}}
time: {t_end: 1.2, output_interval: 0.2}
