# The default campaign (validated against workflow/schemas/config.schema.yaml).
# Run:  snakemake --workflow-profile workflow/profiles/default --cores 2
# Other plans / resolutions:  --config plan=config/plans/table_b2.tsv resolution=medium

# which runs: a table with one row per run (run_id, h_b_mm, tau_y_b)
plan: config/plans/quickstart.tsv
# resolution preset: config/presets/<resolution>.yaml (smoke, coarse, medium, paper)
resolution: coarse

# surge material (phase 0) and bed material (phase 1; its tau_y comes from the plan)
surge: {name: surge, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
bed: {name: bed, rho0: 1000.0, k: 35.0, n: 0.33, mu_reg: 10000.0}
gravity: {g: 9.81, slope_deg: 20.0}
# flume keys other than the bed (sph/schemas/run.schema.yaml, $defs.flume)
flume: {x_gate: -1.26, reservoir_length: 0.40, reservoir_area: 0.05,
        bed_length: 0.30, runout_length: 0.30}

# dam-break segment: until the front reaches stop_at_front_x (or t_end); frames every
# 0.25 s (no diagnostic or figure reads them: the downstream segments start from its state)
dambreak: {stop_at_front_x: -0.083, t_end: 5.0, output_interval: 0.25}
# downstream segments: t_end on the segment clock (science.md section 3)
downstream: {t_end: 10.0}
# downstream frame interval [s] (the study wrote 0.01 s): the diagnostics average the
# surge body and interface stress over frames and differentiate the entrained volume
output_interval: 0.05
