$schema: "https://json-schema.org/draft/2020-12/schema"
description: One row of a campaign plan (config/plans/*.tsv).
type: object
additionalProperties: false
required: [run_id, h_b_mm, tau_y_b]
properties:
  run_id: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: "unique run name, e.g. hb06_tau058"}
  h_b_mm: {type: number, minimum: 0, description: "bed depth [mm]; 0 is the immobile-bed control"}
  tau_y_b: {type: number, minimum: 0, description: "bed yield stress [Pa]"}
