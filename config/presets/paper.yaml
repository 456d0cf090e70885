# Resolution preset "paper": the reference study's resolution (science.md): dp = 0.5 mm,
# h = 1.4 mm (h/dp = 2.8, about 100 neighbours), c0 = 25 m/s; with the study's cap
# mu_reg = 1e4 Pa s in the run file's phases. About 200 000 surge particles: a GPU job.
numerics: {dp: 0.0005, h_over_dp: 2.8, c0: 25.0, wall_hold: 2.0}
# Kept as the study's numerics (c0 fixed, h/dp 2.8). Our sensitivity chart found h/dp 2.8
# stopped by 'particle through a wall' at dp = 4 and 8 mm until the walls' pressure was
# floored at zero (2026-12-18, sph/walls.py), with which it completes (untested at
# 0.5 mm); c0: auto would choose a smaller c0 downstream; see README "Sensitivity campaign".
# wall_hold: 2 (ours, not the study's; 2026-12-24): at h/dp 2.8 the pressure force hardly
# holds the first fluid row at its lattice height, and at dp 8 mm the control's resting
# residue sank into the floor until 'particle through a wall' (sph/walls.py; README
# "Tensile clumping", At the study's kernel size).
