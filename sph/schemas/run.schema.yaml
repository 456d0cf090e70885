$schema: "https://json-schema.org/draft/2020-12/schema"
title: sph run file
description: >
  One simulation. SI units throughout (m, s, kg, Pa, Pa s, Pa s^n). Every key not
  given takes the default shown here; the resolved file (defaults filled in) is stored
  in every output. Every number must be finite (YAML's .nan, .inf and -.inf are
  refused) and within the range given here; besides (sph/config.py, _cross_checks):
  every length of the scene spans at least one particle spacing dp (at most 1e8), a
  periodic length at least three neighbour cells, each phase's rho0 lies inside the
  density guards, and the scene must fit in the machine's memory (sph/resources.py).
type: object
additionalProperties: false
required: [scene, phases, numerics, time]
properties:
  name:
    type: string
    description: free label of the run, copied into the outputs
  backend:
    enum: [cpu, cuda]
    default: cpu
    description: "where the step runs. cpu: numba on the CPU cores; cuda: an NVIDIA GPU (numba-cuda, pip install 'sph-entrainment[gpu]'; the same kernels compiled for the device, results equal to the cpu backend's at round-off; the run fails at start with the reason when numba-cuda or a GPU is missing)"
  preset:
    type: string
    description: "a YAML file of run-file keys (path relative to the run file, e.g. ../presets/coarse.yaml) that this file is merged over; its values are in the resolved file"
  scene:
    type: object
    description: the geometry; `type` picks the builder, the other keys are its own (see $defs)
    required: [type]
    properties:
      type:
        enum: [flume, still_tank, channel, layer, dambreak]
  phases:
    type: array
    minItems: 1
    description: materials; the scene's fluid is phase 0
    items:
      type: object
      additionalProperties: false
      required: [name, tau_y, k, n, mu_reg]
      properties:
        name: {type: string, minLength: 1}
        rho0: {type: number, exclusiveMinimum: 0, maximum: 1.0e+5, default: 1000.0, description: "rest density [kg m-3]; must lie between numerics.rho_min and numerics.rho_max (the density guards), at most 1e5 (no material is denser than 2.3e4)"}
        tau_y: {type: number, minimum: 0, maximum: 1.0e+6, description: "yield stress [Pa], at most 1e6 (1 MPa: a soil, not a viscoplastic fluid)"}
        k: {type: number, exclusiveMinimum: 0, maximum: 1.0e+8, description: "consistency [Pa s^n] (the viscosity for n = 1), at most 1e8 (pitch)"}
        n: {type: number, exclusiveMinimum: 0, maximum: 1, description: "flow index [-]"}
        mu_reg: {type: number, exclusiveMinimum: 0, maximum: 1.0e+8, description: "viscosity cap of the regularised law [Pa s], at most 1e8 (pitch; the study's cap is 1e4)"}
  gravity:
    type: object
    additionalProperties: false
    default: {}
    description: gravity (g sin(theta), -g cos(theta)) in the channel frame
    properties:
      g: {type: number, minimum: 0, maximum: 1000, default: 9.81, description: "magnitude [m s-2], at most 1000 (100 g)"}
      slope_deg: {type: number, minimum: -90, maximum: 90, default: 0.0, description: "slope theta [deg]; 90 drives along x alone"}
  numerics:
    type: object
    additionalProperties: false
    required: [dp, c0]
    properties:
      dp: {type: number, exclusiveMinimum: 0, description: "particle spacing [m]"}
      c0:
        description: "numerical speed of sound [m s-1], or auto: the smallest value keeping the Mach number at most mach_max and the hydrostatic density variation at most density_variation_max for the scene's expected velocity and deepest column (sph/soundspeed.py; the choice is recorded in run.json as sound_speed)"
        oneOf:
          - {type: number, exclusiveMinimum: 0, maximum: 1.0e+4}
          - {const: auto}
      mach_max: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.1, description: "c0: auto keeps the expected velocity at most this fraction of c0"}
      density_variation_max: {type: number, exclusiveMinimum: 0, maximum: 0.2, default: 0.005, description: "c0: auto keeps the hydrostatic density variation p/(rho0 c0^2) at most this. 0.005, not the study's 3 %: on the coarse control segment 3 % (c0 3.8 m/s) gave a 19 % slower surge body than c0 = 20 m/s, 1 % 7.6 %, 0.5 % 4.2 %; on the exact film 3 % doubled the error (README 'Sensitivity campaign')"}
      expected_velocity: {type: number, minimum: 0, maximum: 1000, description: "c0: auto: the flow's expected peak speed [m s-1] (default: the scene's estimate, sph/soundspeed.py)"}
      h_over_dp: {type: number, minimum: 1.0, maximum: 4.0, default: 1.3, description: "smoothing length over spacing (support 2h)"}
      gamma: {type: number, exclusiveMinimum: 1, maximum: 10, default: 7.0, description: "Tait exponent (7 for water), at most 10"}
      cfl: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.2, description: "A_CFL of eq. A.1: the acoustic step (with time_stepping dual, the acoustic sub-step)"}
      time_stepping: {enum: [acoustic, dual], default: dual, description: "acoustic: every quantity advances with the acoustic step of eq. A.1 (the reference's scheme); dual: dual-criteria time stepping (Zhang, Rezavand & Hu 2020): advection steps set by the flow (advection_cfl) carry the neighbour-list-scale quantities, the viscous step and shifting, acoustic sub-steps (cfl) the pressure and density (sph/integrate.py)"}
      advection_cfl: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.25, description: "time_stepping dual: the advection step is advection_cfl min(h/|v|max, sqrt(h/|a|max))"}
      advection_step_max: {type: number, exclusiveMinimum: 0, maximum: 10000, default: 20.0, description: "time_stepping dual: the advection step is at most this many acoustic times h/c0 (a bound for a flow at rest; the flow's criteria bind first in a moving one)"}
      rho_min: {type: number, exclusiveMinimum: 0, maximum: 1.0e+5, default: 500.0, description: "lower density guard [kg m-3]"}
      rho_max: {type: number, exclusiveMinimum: 0, maximum: 1.0e+5, default: 3000.0, description: "upper density guard [kg m-3]"}
      density_diffusion: {type: number, minimum: 0, maximum: 1, default: 0.1, description: "the density diffusion's delta (0 switches it off)"}
      density_diffusion_scheme: {enum: [fourtakas, antuono], default: fourtakas, description: "what the density diffusion leaves alone (sph/diffusion.py): fourtakas, the hydrostatic density gradient of a fluid at rest (Fourtakas et al. 2019); antuono, every linear density field, from renormalised density gradients (Antuono et al. 2010), one more neighbour loop per force evaluation"}
      artificial_viscosity: {type: number, minimum: 0, maximum: 1, default: 0.0, description: "Monaghan alpha (0 in the study; 0.01-0.1 usual, 1 the classical shock value)"}
      viscosity: {enum: [implicit, explicit, none], default: implicit, description: "treatment of the viscous stress. implicit: one backward-Euler solve per step (Picard-frozen viscosity, block-Jacobi conjugate gradients), no viscous bound on the time step; explicit: the reference's, with the bound rho h^2/mu of eq. A.1; none: inviscid, artificial viscosity only"}
      implicit_tolerance: {type: number, exclusiveMinimum: 0, maximum: 0.01, default: 2.0e-7, description: "implicit solve: mass-weighted RMS velocity error at which it stops [m s-1]; keep it below 1 % of the slowest speed that matters (2e-7 is 1 % of the creep of a 10 mm layer at 24 deg and mu_reg = 1e4 Pa s); at most 0.01 (10 % of a 0.1 m/s surge: above it the solve stops before it starts)"}
      implicit_relative_tolerance: {type: number, exclusiveMinimum: 0, maximum: 1, default: 1.0e-3, description: "implicit solve: it also stops only below this fraction of the step's velocity change dt |a| (for slow flows, whose changes are below implicit_tolerance)"}
      viscous_preconditioner: {enum: [auto, block-jacobi, amg], default: auto, description: "implicit solve's preconditioner. block-jacobi: the exact 2x2 diagonal blocks; amg: smoothed-aggregation multigrid (pyamg) on the Morris part, for stiff steps (dual time stepping); auto: amg where a step's stiffness mu dt/(rho h^2) exceeds 200, else block-jacobi (the cuda backend has block-jacobi only)"}
      implicit_max_iterations: {type: integer, minimum: 1, maximum: 100000, default: 500, description: "implicit solve: iterations before the run fails with 'viscous solver'"}
      viscous_operator: {enum: [hybrid, stress], default: hybrid, description: "stress: divergence of the whole stress tensor (the reference's path; lattice null modes); hybrid: compact Morris form for div(mu grad v) plus the stress form for div(mu grad v^T)"}
      lattice_normalisation: {type: boolean, default: true, description: "divide the pressure, stress and viscous sums by the particle's kernel-sum factor tr(B)/2 (clipped to 0.97..1.03)"}
      integrator: {enum: [symplectic, pec], default: symplectic, description: "symplectic: two force evaluations per step; pec: one (PySPH's scheme)"}
      shifting:
        type: object
        additionalProperties: false
        default: {}
        properties:
          enabled: {type: boolean, default: true}
          coefficient: {type: number, maximum: 0, default: -10.0, description: "A of dr = A h |v| dt grad C"}
          surface_threshold: {type: number, minimum: 0, exclusiveMaximum: 2, default: 1.5, description: "free surface where div r is below this"}
          consistent: {type: boolean, default: false, description: "count each shift in the continuity equation: density follows the particles, so a flowing free surface no longer swells and a sealed fluid's pressure no longer climbs, at the cost of one more pass, in violent flows a smaller density-rate time step (3-5x the steps; spread: 1.8-2.4x fewer than that), and a changed flowing answer: a dam-break surge runs shorter (README 'Known defect', 'Tensile clumping')"}
          spread: {type: boolean, default: false, description: "with consistent: spread each shift's density change over the particle's kernel, conservatively (the shift's total volume change kept to rounding), before it is applied: its particle-scale part otherwise drives a continuity rate that the density-rate bound follows (sph/integrate.py spread_shift_density; README 'Tensile clumping'); false: the raw per-particle change; true without consistent is refused"}
          clamp: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.1, description: "largest shift per step and component, in dp"}
          scheme: {enum: [lind, delta-plus], default: lind, description: "lind: the reference's, dr = A h |v| dt grad C scaled down near the free surface; delta-plus: lind's shift plus a close-pair part after Sun et al. (2017) on pairs closer than 0.7 dp, acting at the free surface too but never outwards: keeps every pair apart with lind's flow (sph/shifting.py)"}
          tensile_r: {type: number, exclusiveMinimum: 0, maximum: 10, default: 0.2, description: "scheme delta-plus: R of the close-pair weight 1 + R max((W(r)/W(dp))^4 - (W(0.7 dp)/W(dp))^4, 0), W the kernel of h = 1.3 dp at any h_over_dp (Sun et al. 2017: 0.2; above 0: the plain sum is scheme lind's)"}
      wall_beta_max: {type: number, minimum: 1, default: 2.0, description: "cap of the wall mirror factor beta = 1 + d_b/d_i (2: the reference ghost v_b = -v_i wherever the distance ratio exceeds it)"}
      wall_pressure: {enum: [clipped, extrapolated], default: clipped, description: "wall particles' pressure: extrapolated: Adami, Hu & Adams (2012) from the fluid neighbours, which goes negative beside a free surface (the hydrostatic term reaches up to 2h into the wall) and then pulls fluid into the wall; clipped: the same floored at zero, as the study's DualSPHysics floors wall densities at rho0 'to prevent absorption of fluid particles by boundaries' (sph/walls.py)"}
      wall_hold: {type: number, minimum: 0, maximum: 10, default: 0.0, description: "eps of the walls' hold on the first fluid row: a particle closer than dp/2 to a wall surface (the first row's lattice height, where the wall mirror assumes it) is pushed along the wall normal by eps |p| (1 - 2 d/dp) / dp per unit volume; zero from dp/2 on, so an ordered layer does not feel it. At the study's h_over_dp 2.8 the pressure force hardly holds the row (its stiffness 0.37 m/s2 per 0.1 dp against 6.1 at h_over_dp 1.3) and a resting residue sinks into the floor (sph/walls.py); 0 switches it off"}
      neighbour_skin: {type: number, minimum: 0, maximum: 1, default: 0.2, description: "Verlet skin, in h"}
      kappa: {type: number, exclusiveMinimum: 0, default: 0.001, description: "density-rate factor of eq. A.1"}
      dt_min: {type: number, exclusiveMinimum: 0, default: 1.0e-9, description: "time-step floor [s]: below it the run fails"}
  restart:
    type: object
    additionalProperties: false
    default: {}
    description: "how a downstream segment (sph run --restart-from) takes the surge over from the state (sph/restart.py)"
    properties:
      surge: {enum: [kept, regenerated], default: kept, description: "kept: every surge particle as the state left it (positions, velocities, densities, stresses); regenerated: the study's procedure (science.md section 3), which rebuilt the surge in a new DualSPHysics case: the same particles at rest density (zero pressure), no stress, and one uniform velocity along the channel, velocity_factor times the surge's mean, left to re-develop"}
      velocity_factor: {type: number, exclusiveMinimum: 0, maximum: 10, default: 1.0, description: "regenerated: the uniform velocity over the surge's mass-weighted mean velocity along the channel at the restart"}
  time:
    type: object
    additionalProperties: false
    required: [t_end]
    properties:
      t_end: {type: number, exclusiveMinimum: 0, maximum: 1.0e+4, description: "end time [s] since the start; with --restart-from, on the segment clock (seconds after the restart). At most 1e4 s (the coarse flume takes about 85 s of wall time per simulated second: 1e4 s is 10 days)"}
      output_interval: {type: number, exclusiveMinimum: 0, default: 0.05, description: "frame interval [s]; at most 1e5 frames per run (t_end / output_interval)"}
      segment_start: {type: number, minimum: 0, default: 0.0, description: "time [s] at which this segment's clock starts (science.md section 3)"}
      checkpoint_interval: {type: number, exclusiveMinimum: 0, default: 600.0, description: "wall-clock seconds between checkpoints"}
      stop_at_front_x: {type: number, description: "end the run when the surge front (the frontmost particle of phase 0) reaches this x [m] (the dam-break segment: -0.083); the time it happened is recorded in state.nc and run.json"}

$defs:
  flume:
    type: object
    additionalProperties: false
    required: [type]
    description: "the study's flume (geometry.md; channel frame, x = 0 the bed's upstream edge); phase 0 is the surge, phase 1 the bed. Lengths are rounded to the lattice (dp)."
    properties:
      type: {const: flume}
      x_gate: {type: number, exclusiveMaximum: 0, default: -1.26, description: "gate position [m] (upstream of the bed, negative); calibrated so the front reaches x = -0.083 m about 2.4 s after release (README)"}
      reservoir_length: {type: number, exclusiveMinimum: 0, default: 0.40, description: "back wall to gate, along the floor [m]"}
      reservoir_area: {type: number, exclusiveMinimum: 0, default: 0.05, description: "surge material per unit width [m2], below a free surface horizontal in the lab"}
      back_wall_height: {type: number, exclusiveMinimum: 0, description: "[m] (default 1.5 x the depth at the gate)"}
      bed_length: {type: number, exclusiveMinimum: 0, default: 0.30, description: "bed recess length L_b [m]"}
      bed_depth: {type: number, minimum: 0, default: 0.0, description: "bed recess depth h_b [m] (0: plain rigid floor)"}
      runout_length: {type: number, exclusiveMinimum: 0, default: 0.30, description: "channel beyond the bed, to the outflow [m]"}
  still_tank:
    type: object
    additionalProperties: false
    required: [type, width, depth]
    properties:
      type: {const: still_tank}
      width: {type: number, exclusiveMinimum: 0, description: "tank width [m]"}
      depth: {type: number, exclusiveMinimum: 0, description: "fluid depth [m]"}
      tank_height: {type: number, exclusiveMinimum: 0, description: "wall height [m] (default 1.5 depth)"}
  channel:
    type: object
    additionalProperties: false
    required: [type, length, gap]
    properties:
      type: {const: channel}
      length: {type: number, exclusiveMinimum: 0, description: "periodic length [m]"}
      gap: {type: number, exclusiveMinimum: 0, description: "distance between the plates [m]"}
      plate_velocity: {type: number, minimum: -1000, maximum: 1000, default: 0.0, description: "velocity of the upper plate [m s-1] (Couette); slower than numerics.c0"}
  layer:
    type: object
    additionalProperties: false
    required: [type, length, depth]
    properties:
      type: {const: layer}
      length: {type: number, exclusiveMinimum: 0, description: "periodic length [m]"}
      depth: {type: number, exclusiveMinimum: 0, description: "layer depth [m]"}
  dambreak:
    type: object
    additionalProperties: false
    required: [type, column_width, column_height, tank_length, tank_height]
    properties:
      type: {const: dambreak}
      column_width: {type: number, exclusiveMinimum: 0, description: "[m]"}
      column_height: {type: number, exclusiveMinimum: 0, description: "[m]"}
      tank_length: {type: number, exclusiveMinimum: 0, description: "[m]"}
      tank_height: {type: number, exclusiveMinimum: 0, description: "[m]"}
      wall_layers: {type: integer, minimum: 1, maximum: 20, description: "wall layers (default: enough for the kernel, ceil(2 h / dp) <= 8)"}
