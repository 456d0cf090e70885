# Resolution preset "medium": dp = 2 mm (about 20 000 particles in the flume).
numerics: {dp: 0.002, h_over_dp: 1.3, c0: auto}
# c0: auto (sph/soundspeed.py, README 'Sensitivity campaign'): the solver takes the
# smallest c0 with Mach <= 0.1 and density variation <= 3 % for each segment: about
# 20 m/s for the dam break, 4-5 m/s for the slow downstream segments (run.json: sound_speed).
