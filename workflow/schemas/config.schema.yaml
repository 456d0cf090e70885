$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  The campaign configuration (config/config.yaml). SI units unless a key says mm. Every
  number must be finite (YAML's .nan and .inf are refused) and within the ranges given
  here; the run files built from it are checked against sph's run schema as well, all
  before any job starts (workflow/rules/common.smk).
type: object
additionalProperties: false
required: [plan, resolution, surge, bed, gravity, dambreak, downstream]
properties:
  plan: {type: string, description: "plan table (TSV; path relative to the repository): run_id, h_b_mm, tau_y_b and optionally resolution (a preset or auto, per row)"}
  resolution: {enum: [smoke, xcoarse, coarse, medium, fine, paper, auto], description: "resolution preset, config/presets/<resolution>.yaml, of the rows without their own; auto: per row, the coarsest of auto_presets with at least 3 particles across its bed (the control at every preset used)"}
  auto_presets:
    type: array
    items: {enum: [smoke, xcoarse, coarse, medium, fine, paper]}
    minItems: 1
    uniqueItems: true
    default: [coarse, medium, fine]
    description: "the presets resolution auto chooses from, coarsest first"
  numerics:
    type: object
    default: {}
    description: "numerics keys (sph's run schema, numerics) merged over every preset's for the flume campaign's runs: dam breaks, calibrations and downstream segments (not the sensitivity campaign's plan rows), e.g. {density_diffusion_scheme: antuono} (config/numerics/antuono.yaml); each preset's calibrated gate is then its calibration-table row for this override; the run files built with it are checked against the run schema before any job starts"
  calibration: {type: string, default: config/calibration.tsv, description: "the calibrated gate of each preset (TSV; sph calibrate --record writes it); read where flume.x_gate is calibrated"}
  discretisation_errors: {type: string, default: config/discretisation_errors.tsv, description: "estimated discretisation error of each campaign number per preset (TSV; python -m analysis convergence --errors writes it); the run table quotes it"}
  convergence:
    type: object
    additionalProperties: false
    default: {plan: config/plans/convergence.tsv, presets: [xcoarse, coarse, medium]}
    description: "the convergence target (snakemake convergence): its plan's runs at each preset, each with its own dam break and calibrated gate"
    properties:
      plan: {type: string, default: config/plans/convergence.tsv}
      presets:
        type: array
        items: {enum: [smoke, xcoarse, coarse, medium, fine, paper]}
        minItems: 2
        uniqueItems: true
        default: [xcoarse, coarse, medium]
  surge:
    type: object
    additionalProperties: false
    required: [name, tau_y, k, n, mu_reg]
    properties:
      name: {type: string}
      rho0: {type: number, exclusiveMinimum: 0, maximum: 1.0e+5, default: 1000.0}
      tau_y: {type: number, minimum: 0, maximum: 1.0e+6, description: "surge yield stress [Pa]"}
      k: {type: number, exclusiveMinimum: 0, maximum: 1.0e+8}
      n: {type: number, exclusiveMinimum: 0, maximum: 1}
      mu_reg: {type: number, exclusiveMinimum: 0, maximum: 1.0e+8}
  bed:
    type: object
    additionalProperties: false
    required: [k, n, mu_reg]
    properties:
      name: {type: string, default: bed}
      rho0: {type: number, exclusiveMinimum: 0, maximum: 1.0e+5, default: 1000.0}
      k: {type: number, exclusiveMinimum: 0, maximum: 1.0e+8}
      n: {type: number, exclusiveMinimum: 0, maximum: 1}
      mu_reg: {type: number, exclusiveMinimum: 0, maximum: 1.0e+8}
  gravity:
    type: object
    additionalProperties: false
    properties:
      g: {type: number, minimum: 0, maximum: 1000, default: 9.81}
      slope_deg: {type: number, minimum: 0, maximum: 90, default: 20.0}
  flume:
    type: object
    default: {}
    description: flume keys other than bed_depth (see sph's run schema, $defs.flume)
    additionalProperties: false
    properties:
      x_gate:
        description: "gate position [m]: a number for every preset, or calibrated (the default): each preset's row of the calibration table"
        oneOf:
          - {type: number, exclusiveMaximum: 0}
          - {const: calibrated}
      reservoir_length: {type: number, exclusiveMinimum: 0}
      reservoir_area: {type: number, exclusiveMinimum: 0}
      back_wall_height: {type: number, exclusiveMinimum: 0}
      bed_length: {type: number, exclusiveMinimum: 0}
      runout_length: {type: number, exclusiveMinimum: 0}
  dambreak:
    type: object
    additionalProperties: false
    required: [t_end]
    properties:
      stop_at_front_x: {type: number, default: -0.083, description: "[m]"}
      t_end: {type: number, exclusiveMinimum: 0, maximum: 1.0e+4, description: "[s] since the gate opened"}
      output_interval: {type: number, exclusiveMinimum: 0, default: 0.25, description: "frame interval of the dam-break segment [s]; coarser than the downstream one because no diagnostic or figure reads these frames (the downstream segments start from its state.nc)"}
      checkpoint_interval: {type: number, exclusiveMinimum: 0, description: "wall seconds between checkpoints (default 600)"}
  downstream:
    type: object
    additionalProperties: false
    required: [t_end]
    properties:
      t_end: {type: number, exclusiveMinimum: 0, maximum: 1.0e+4, description: "[s] on the segment clock"}
      checkpoint_interval: {type: number, exclusiveMinimum: 0, description: "wall seconds between checkpoints (default 600)"}
      restart:
        type: object
        additionalProperties: false
        description: "how the downstream segments take the surge over from the dam break (the run file's restart key; default: kept as the state left it); surge: regenerated imitates the study's rebuilt surge (README \"The control against the study's timeline\")"
        properties:
          surge: {enum: [kept, regenerated]}
          velocity_factor: {type: number, exclusiveMinimum: 0, maximum: 10}
  output_interval: {type: number, exclusiveMinimum: 0, default: 0.05, description: "frame interval [s]"}
  sensitivity_film_plan: {type: string, description: "the sensitivity campaign's exact-solution group (TSV, same columns; default config/plans/sensitivity_film.tsv): the steady capped-HB film of config/sensitivity/film.yaml"}
  backend: {enum: [cpu, cuda], default: cpu, description: "where every simulation rule (dambreak, downstream, sensitivity_run, sensitivity_film_run) steps: cpu (numba threads) or cuda (an NVIDIA GPU, pip install -e '.[gpu]'); cuda puts backend: cuda in the run files (a dam break of its own: its hash changes) and requests one GPU per simulation job (resource gpu, the SLURM profile's --gpus)"}
  sensitivity_plan: {type: string, description: "the sensitivity campaign's plan (TSV; default config/plans/sensitivity.tsv, the full grid config/plans/sensitivity_full.tsv): run_id, c0, mu_reg, dp, h_over_dp, cfl, viscosity, shifting, density_diffusion"}
  sensitivity_base: {type: string, description: "the sensitivity campaign's scene, a run file (default config/sensitivity/base.yaml)"}
  analysis:
    type: object
    default: {}
    description: "where and when the diagnostics sample (analysis.diagnostics.DiagnosticOptions); SI units, times on the segment clock"
    additionalProperties: false
    properties:
      profile_window: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: "x range of the velocity profiles [m]"}
      profile_min_width_dp: {type: number, exclusiveMinimum: 0, description: "profile and body windows widened to at least this many dp"}
      thresholds: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1, description: "moving-volume speed thresholds [m/s]"}
      rate_windows: {type: array, items: {type: number}, minItems: 1, description: "entrainment-rate window centres [s]"}
      rate_window_width: {type: number, exclusiveMinimum: 0, description: "[s]"}
      body_window: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: "x range where h_s and U_s are measured [m]"}
      body_lag: {type: number, minimum: 0, description: "front distance past the body window for a body frame, and behind the front for the interface stress's layer [m]"}
      body_times: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: "segment times whose body frames enter h_s and U_s [s] (default 8-10 s, the quasi-steady body)"}
      interface_times: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: "segment times of the interface stress |tau|_i [s]"}
      momentum_times: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: "[s]"}
      reach_time: {type: number, minimum: 0, description: "time of the flow reach [s]"}
      displaced_dp: {type: number, exclusiveMinimum: 0, description: "bed displacement counted as entrained [dp]"}
