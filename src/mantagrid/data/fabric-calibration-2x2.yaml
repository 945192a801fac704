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
    cells_per_module: 4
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
  made_by: mantagrid 0.4.0 `mantagrid fabric calibrate --sweeps 1 --seeds 3 --cells
    4`
  date: '2026-12-18'
  fit_set: 'paper Table II, no compensation: target reaching, adjacent and diagonal'
  protocol: 'interference scenarios target_adjacent and target_diagonal on 2x2: the
    active sphere on M0 tours (0, -0.1), (0, 0), (0.1, 0), (0, 0) m from M0''s centre
    with the closed-loop position controller (at most 30 s); the passive sphere or
    puck starts at the centre of M2 or M3 with the placement jitter of seeds 0 to
    N-1 (--seeds N; the mean of the seeds'' metrics is fitted); no compensation'
  loss: 1.3526
  evaluations: 13
  fitted:
    slack_ratio: 1.3
    object_friction_scale: 1.0
    young_pa: 500000.0
    elastic2d: stretch
    areal_density_kg_m2: 0.1
    damping: 0.1
  rows:
  - scenario: target_adjacent
    object: sphere
    rmse: 0.029476755712813562
    d_max: 0.0643809578186285
    d_final: 0.036617152953092126
  - scenario: target_adjacent
    object: puck
    rmse: 0.031407186036719804
    d_max: 0.060682641516872395
    d_final: 0.03352760733498799
  - scenario: target_diagonal
    object: sphere
    rmse: 0.030046951972353103
    d_max: 0.05510803892329503
    d_final: 0.04790803983977913
  - scenario: target_diagonal
    object: puck
    rmse: 0.04235483005609486
    d_max: 0.0827561656802988
    d_final: 0.06480982904968065
  note: copied from runs/fabric-calibration/ after the run; the protocol text was
    corrected afterwards (the run used --seeds 3)
