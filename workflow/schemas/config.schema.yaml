$schema: "https://json-schema.org/draft/2020-12/schema"
description: The campaign configuration (config/config.yaml). SI units unless a key says mm.
type: object
additionalProperties: false
required: [plan, resolution, surge, bed, gravity, dambreak, downstream]
properties:
  plan: {type: string, description: "plan table (TSV; path relative to the repository): run_id, h_b_mm, tau_y_b"}
  resolution: {enum: [smoke, coarse, medium, paper], description: "resolution preset, config/presets/<resolution>.yaml"}
  surge:
    type: object
    additionalProperties: false
    required: [name, tau_y, k, n, mu_reg]
    properties:
      name: {type: string}
      rho0: {type: number, exclusiveMinimum: 0, default: 1000.0}
      tau_y: {type: number, minimum: 0, description: "surge yield stress [Pa]"}
      k: {type: number, exclusiveMinimum: 0}
      n: {type: number, exclusiveMinimum: 0, maximum: 1}
      mu_reg: {type: number, exclusiveMinimum: 0}
  bed:
    type: object
    additionalProperties: false
    required: [k, n, mu_reg]
    properties:
      name: {type: string, default: bed}
      rho0: {type: number, exclusiveMinimum: 0, default: 1000.0}
      k: {type: number, exclusiveMinimum: 0}
      n: {type: number, exclusiveMinimum: 0, maximum: 1}
      mu_reg: {type: number, exclusiveMinimum: 0}
  gravity:
    type: object
    additionalProperties: false
    properties:
      g: {type: number, minimum: 0, default: 9.81}
      slope_deg: {type: number, minimum: 0, maximum: 90, default: 20.0}
  flume:
    type: object
    default: {}
    description: flume keys other than bed_depth (see sph's run schema, $defs.flume)
    additionalProperties: false
    properties:
      x_gate: {type: number, exclusiveMaximum: 0}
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
      t_end: {type: number, exclusiveMinimum: 0, description: "[s] since the gate opened"}
  downstream:
    type: object
    additionalProperties: false
    required: [t_end]
    properties:
      t_end: {type: number, exclusiveMinimum: 0, description: "[s] on the segment clock"}
  output_interval: {type: number, exclusiveMinimum: 0, default: 0.05, description: "frame interval [s]"}
