# Resolution preset "xcoarse": dp = 8 mm with the campaign's numerics (those of coarse,
# medium and fine: c0 auto at 0.5 % density variation, dual time stepping, pec sub-steps
# at CFL 0.6), so that with coarse and medium it is a sequence halving dp and nothing
# else: the coarsest level of the convergence target, whose three levels give an
# observed order (README "Convergence"). It puts 1.5 particles across a 12 mm bed: its
# bed numbers are pre-asymptotic there. Not for campaigns (smoke, also 8 mm, is the CI's
# cheaper preset with a softer c0).
numerics: {dp: 0.008, h_over_dp: 1.3, c0: auto, time_stepping: dual, cfl: 0.6,
           integrator: pec,
           shifting: {scheme: delta-plus, consistent: true, spread: true}}
# shifting delta-plus + consistent + spread (since 2026-12-22; the solver's own default,
# and the smoke and paper presets, are lind): no clumped pairs, the film's and a sealed
# channel's volume kept (README 'Tensile clumping'); x_gate recalibrated for it
# (config/calibration.tsv).
