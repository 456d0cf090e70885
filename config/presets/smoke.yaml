# Resolution preset "smoke": the coarsest that runs (dp = 8 mm), for CI and dry checks
# of the workflow only; it does not resolve the beds.
numerics: {dp: 0.008, h_over_dp: 1.3, c0: 20.0}
