# Resolution preset "fine": dp = 1 mm (57 688 particles in the dam break, 50 000 of them
# surge), the finest
# of resolution: auto (3 particles across the study's 3 mm beds) and the third level of
# the convergence target where its cost is allowed (halving dp from medium: a Richardson
# estimate with the constant refinement ratio 2). Numerics otherwise as coarse and medium.
numerics: {dp: 0.001, h_over_dp: 1.3, c0: auto, time_stepping: dual, cfl: 0.6,
           integrator: pec,
           shifting: {scheme: delta-plus, consistent: true, spread: true}}
# shifting delta-plus + consistent + spread (since 2026-12-22; the solver's own default,
# and the smoke and paper presets, are lind): no clumped pairs, the film's and a sealed
# channel's volume kept (README 'Tensile clumping'); x_gate recalibrated for it
# (config/calibration.tsv).
# Cost (measured 2026-12-18, 2 threads, the first 0.3 s of the dam break, compilation
# excluded): 10.6 x medium's (794.8 s against 75.0 s: 3.5 x the particles, 2.0 x the
# advection and acoustic steps, 13.6 CG iterations per solve against 11.7). By that
# ratio the dam break takes about 3-4 h on 2 cores, its calibration (trial and
# verification) 6-8 h, and a 10 s downstream segment about 2.4 h on one thread (10.6 x
# medium's 13.5 min; not measured): a cluster or GPU (backend: cuda) job. Its gate needs
# a calibration (config/calibration.tsv) first; `sph calibrate --resume` and the
# workflow's calibrate rule go on after a kill.
