# The default campaign (validated against workflow/schemas/config.schema.yaml).
# Run:  snakemake --workflow-profile workflow/profiles/default --cores 2
# Other plans / resolutions:  --config plan=config/plans/table_b2.tsv resolution=medium

# which runs: a table with one row per run (run_id, h_b_mm, tau_y_b; optional resolution)
plan: config/plans/quickstart.tsv
# resolution preset: config/presets/<resolution>.yaml (smoke, xcoarse, coarse, medium, fine, paper)
# of every row without its own; auto: per row, the coarsest of auto_presets that puts at
# least 3 particles across its bed, with a dam break, a gate and a control per preset used
resolution: coarse
auto_presets: [coarse, medium, fine]
# numerics keys merged over every preset's in the flume campaign's runs, each preset's
# gate then its calibration row for this override (README "A numerics override"), e.g.
# --configfile config/config.yaml config/numerics/antuono.yaml; {}: the presets' own
numerics: {}
# the calibrated gate of each preset (sph calibrate --record writes its row; README
# "Calibration"), read where flume.x_gate is calibrated
calibration: config/calibration.tsv
# estimated discretisation error of each campaign number per preset, from the convergence
# target (python -m analysis convergence --errors); the run table quotes it
discretisation_errors: config/discretisation_errors.tsv
# the convergence target (snakemake convergence; README "Convergence"): its plan at each
# preset, each with its own dam break and calibrated gate; three presets halving dp (8, 4,
# 2 mm) give an observed order (add fine, 1 mm, where its cost is allowed)
convergence: {plan: config/plans/convergence.tsv, presets: [xcoarse, coarse, medium]}

# surge material (phase 0) and bed material (phase 1; its tau_y comes from the plan)
surge: {name: surge, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
bed: {name: bed, rho0: 1000.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
gravity: {g: 9.81, slope_deg: 20.0}
# flume keys other than the bed (sph/schemas/run.schema.yaml, $defs.flume); x_gate:
# calibrated reads each preset's gate from the calibration table (a number: every preset)
flume: {x_gate: calibrated, reservoir_length: 0.40, reservoir_area: 0.05,
        bed_length: 0.30, runout_length: 0.30}

# dam-break segment: until the front reaches stop_at_front_x (or t_end); frames every
# 0.25 s (no diagnostic or figure reads them: the downstream segments start from its state)
dambreak: {stop_at_front_x: -0.083, t_end: 5.0, output_interval: 0.25}
# downstream segments: t_end on the segment clock (science.md section 3)
downstream: {t_end: 10.0}
# downstream frame interval [s] (the study wrote 0.01 s): the diagnostics average the
# surge body and interface stress over frames and differentiate the entrained volume
output_interval: 0.05
