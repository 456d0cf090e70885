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
# Cost (measured 2026-12-22, 2 threads, the dam break's first 0.1 s, one after the other
# with medium's, nothing else running): 10.2 x medium's (618.7 s against 60.9 s: 3.5 x the
# particles, 1.9 x the advection and 2.25 x the acoustic steps, 16.4 CG iterations per
# solve against 15.1; under lind 10.6 x over the first 0.3 s, 2026-12-18). Measured
# 2026-12-24 (README 'Convergence', the fourth level): the dam break from medium's gate
# took 4 909 s to 1.5 s on 2 threads (8.2 x medium's) and 1 428 s more to its arrival at
# 2.511 s, about 1.8 h; in the afternoon, from its own gate, 58 min to its arrival.
# A 10 s downstream segment is 4.6-7.1 h on one thread by the first ratio (10.2 x
# medium's 27-42 min; not measured): a cluster or GPU (backend: cuda) job. Its gate,
# x_gate -1.113 m (config/calibration.tsv, 2026-12-24: the calibration's trial from
# that gate arrived at 2.395 s in 64 min on 2 threads, the workflow's dam break at
# 2.397 s); `sph calibrate --resume` and the workflow's calibrate rule go on after a
# kill.
