# Resolution preset "fine": dp = 1 mm (about 80 000 particles in the flume), the finest
# of resolution: auto (3 particles across the study's 3 mm beds) and the third level of
# the convergence target where its cost is allowed (halving dp from medium: a Richardson
# estimate with the constant refinement ratio 2). Numerics otherwise as coarse and medium.
numerics: {dp: 0.001, h_over_dp: 1.3, c0: auto, time_stepping: dual, cfl: 0.6,
           integrator: pec}
# Cost not measured on CPUs: by the medium runs' scaling (4 x the particles, about 2 x the
# steps) about 8 x medium per run, i.e. hours per downstream segment on 2 cores; a cluster
# or GPU (backend: cuda) job. Its gate needs a calibration (config/calibration.tsv) first.
