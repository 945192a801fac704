# The paper's draped sheet as fitted to Table II, at the converged resolution.
config:
  timestep_s: 0.001
  control_period_s: 0.1
  rest_height_m: 0.7
  stroke_m: 0.2
  fabric:
    radius_m: 0.01
    contact_solref_timeconst_s: 0.004
    friction:
    - 0.1
    - 0.001
    - 0.0001
    kind: draped
    slack_ratio: 1.3
    cells_per_module: 8
    drape_cells_per_module: 16
    areal_density_kg_m2: 0.1
    young_pa: 500000.0
    poisson: 0.3
    thickness_m: 0.001
    damping: 0.1
    elastic2d: stretch
    vertex_drag_per_s: 0.0
    object_friction_scale: 1.0
  actuator:
    kp_n_per_m: 20000.0
    carriage_mass_kg: 0.2
    damping_ratio: 1.0
    timeconst_s: 0.05
  tracker:
    rate_hz: 120.0
    noise_std_m: 0.0
    dropout_probability: 0.0
  solver_iterations: 50
  solver_tolerance: 1.0e-06
  fabric_settle_s: 1.5
  object_settle_s: 0.5
  drop_height_m: 0.003
  lost_below_rest_m: null
provenance:
  made_from: src/mantagrid/data/fabric-calibration-2x2.yaml (fitted at 4 cells per
    module)
  change: cells_per_module 8, the converged resolution (docs/fabric.md, 'Resolution');
    nothing refitted
  check: 'docs/results/fabric-calibration/check-n8: loss 0.82 here (1.35 at 4 cells),
    three of four fit rows within 2x'
  use: the draped sheet the controllers are tuned on (data/control-draped.yaml) and
    the experiments in docs/results/draped-calibrated are run on
