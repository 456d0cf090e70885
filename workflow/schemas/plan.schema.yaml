$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  One row of a campaign plan (config/plans/*.tsv). Every number must be finite (an
  empty cell reads as NaN and is refused, as are nan and inf).
type: object
additionalProperties: false
required: [run_id, h_b_mm, tau_y_b]
properties:
  run_id: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: "unique run name, e.g. hb06_tau058"}
  h_b_mm: {type: number, minimum: 0, maximum: 1000, description: "bed depth [mm]; 0 is the immobile-bed control; at most 1000 (the study's beds are 3-42 mm)"}
  resolution: {enum: [smoke, xcoarse, coarse, medium, fine, paper, auto], description: "optional: this row's resolution preset (auto: the coarsest of the config's auto_presets with at least 3 particles across its bed); empty: the config's resolution"}
  tau_y_b: {type: number, minimum: 0, maximum: 1.0e+6, description: "bed yield stress [Pa], at most 1e6 (as a run file's tau_y)"}
