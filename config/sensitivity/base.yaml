# The sensitivity campaign's scene (science.md section 6, the study's Appendix A): rigid
# bed, slope 16 deg, a smaller reservoir, 0.6 m from the back wall to the outflow, 0.8 s
# of flow. OUR choices (the study gives no drawing): reservoir 0.10 m long holding
# 0.015 m2 (with 0.01 m2 the surge stopped 60 mm short of the window, at dp = 4 and
# 8 mm; with 0.015 m2 its front passes the window at 0.3 s and creeps to a stop about
# 0.1 m past it by 0.8 s, dp = 8 mm), gate at x = -0.25 m so that the profile window 250 mm downstream of the gate
# is x in [-0.005, 0.005] m; back wall at x = -0.35 m, outflow at x = +0.25 m
# (bed_length + runout_length; bed_depth 0, so the "bed" is plain rigid floor).
# Each plan row of config/plans/sensitivity*.tsv overrides numerics.{c0, dp, h_over_dp,
# cfl, viscosity, shifting.enabled, density_diffusion} and phases[0].mu_reg
# (workflow/rules/sensitivity.smk).  Check:  sph scene config/sensitivity/base.yaml --png F
name: sensitivity-base
scene: {type: flume, x_gate: -0.25, reservoir_length: 0.10, reservoir_area: 0.015,
        bed_length: 0.05, runout_length: 0.20, bed_depth: 0.0}
phases:
  - {name: surge, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
gravity: {g: 9.81, slope_deg: 16.0}
numerics: {dp: 0.002, c0: 10.0, h_over_dp: 1.3, cfl: 0.2, viscosity: implicit,
           density_diffusion: 0.1, shifting: {enabled: true}}
time: {t_end: 0.8, output_interval: 0.05}
