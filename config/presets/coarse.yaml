# Resolution preset "coarse": a laptop campaign (about 5 000 particles in the flume).
# Merged under a run file that names it (`preset: ../presets/coarse.yaml`); the run
# file's own keys win.
numerics: {dp: 0.004, h_over_dp: 1.3, c0: auto}
# c0: auto (sph/soundspeed.py, README 'Sensitivity campaign'): the solver takes the
# smallest c0 with Mach <= 0.1 and density variation <= 3 % for each segment: about
# 20 m/s for the dam break, 4-5 m/s for the slow downstream segments (run.json: sound_speed).
