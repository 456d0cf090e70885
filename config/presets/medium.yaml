# Resolution preset "medium": dp = 2 mm (about 20 000 particles in the flume).
numerics: {dp: 0.002, h_over_dp: 1.3, c0: auto, time_stepping: dual, cfl: 0.6,
           integrator: pec,
           shifting: {scheme: delta-plus, consistent: true, spread: true}}
# shifting delta-plus + consistent + spread (since 2026-12-22; the solver's own default,
# and the smoke and paper presets, are lind): no clumped pairs, the film's and a sealed
# channel's volume kept (README 'Tensile clumping'); x_gate recalibrated for it
# (config/calibration.tsv).
# c0: auto (sph/soundspeed.py, README 'Sensitivity campaign'): the solver takes the
# smallest c0 with Mach <= 0.1 and density variation <= 0.5 % for each segment: about
# 19 m/s for the dam break, 9-12 m/s for the slow downstream segments (run.json:
# sound_speed). time_stepping dual with acoustic sub-steps at CFL 0.6 of the one-evaluation
# pec integrator (sph/integrate.py; README 'Time stepping': on the medium control segment
# 1.28x cheaper than symplectic sub-steps at CFL 0.4, front 0.12 % apart): measured
# against the acoustic scheme at the study's CFL 0.2 by `sph bench --scene downstream-medium`.
