# Resolution preset "medium": dp = 2 mm (about 20 000 particles in the flume).
numerics: {dp: 0.002, h_over_dp: 1.3, c0: 20.0}
