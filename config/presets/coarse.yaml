# Resolution preset "coarse": a laptop campaign (about 5 000 particles in the flume).
# Merged under a run file that names it (`preset: ../presets/coarse.yaml`); the run
# file's own keys win.
numerics: {dp: 0.004, h_over_dp: 1.3, c0: 20.0}
