inner_edge_sag_m: 0.0
outer_edge_sag_m: 0.0
interior_sag_m: -0.11730123530093141
edge_profile_exponent: 1.0
interior_profile_exponent: 1.0
stretch_gain: 0.0
slack_ratio: 1.3
cross_stretch: 0.0
margin_m: 0.0
margin_droop: 2.0
contact_offset_m: 0.01
cloth_carry_gain: 0.33283164770471524
cloth_carry_length_m: 0.5
linear_damping_per_s:
  sphere: 0.0
  egg: 0.0
  apple: 0.8668044798923245
  dice: 1.7832988800269185
  cube: 0.5262246998569935
  puck: 0.0
  cylinder: 0.47066968012786436
default_linear_damping_per_s: 0.0
object_friction:
  sphere:
  - 0.5
  - 0.005
  - 0.006213679912198343
  egg:
  - 0.5
  - 0.005
  - 0.003219319276441865
  apple:
  - 0.5
  - 0.005
  - 0.007293999386368531
  dice:
  - 0.4177374284274844
  - 0.005
  - 0.002
  cube:
  - 0.4299333565611594
  - 0.005
  - 0.002
  puck:
  - 0.40787071530516567
  - 0.005
  - 0.002
  cylinder:
  - 0.4557647468726342
  - 0.005
  - 0.002
provenance:
  made_by: mantagrid 0.7.0 `mantagrid surface calibrate --grid 2x2 --fabric-config
    src/mantagrid/data/fabric-draped-fitted.yaml --cloth-carry`
  reference: the MuJoCo fabric backend (FabricPlatform) on the default FabricPlatformConfig
  fabric_config:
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
  grid: 2x2
  seed: 0
  shape_samples:
  - level
  - tilt x 0.15
  - tilt y 0.10
  - tilt diagonal
  - saddle
  - corner +0.20
  - centre -0.15
  - centre +0.15
  - M0 plane tilt
  - pass M0->M1
  - held-out random 0
  - held-out random 1
  - held-out random 2
  shape_rmse_m: 0.0201
  shape_rmse_bilinear_only_m: 0.2141
  shape_rmse_per_sample_m:
    level: 0.00909
    tilt x 0.15: 0.01741
    tilt y 0.10: 0.01325
    tilt diagonal: 0.01954
    saddle: 0.01222
    corner +0.20: 0.0151
    centre -0.15: 0.03494
    centre +0.15: 0.04314
    M0 plane tilt: 0.01278
    pass M0->M1: 0.01319
  shape_rmse_held_out_m:
    held-out random 0: 0.05133
    held-out random 1: 0.0716
    held-out random 2: 0.03039
  trajectories:
  - object: sphere
    ramp_slope: 0.4
    damping_per_s: 0.0
    friction:
    - 0.5
    - 0.005
    - 0.006214
    path_rmse_catalogue_m: 0.071
    path_rmse_fitted_m: 0.0183
  - object: egg
    ramp_slope: 0.4
    damping_per_s: 0.0
    friction:
    - 0.5
    - 0.005
    - 0.003219
    path_rmse_catalogue_m: 0.0542
    path_rmse_fitted_m: 0.0119
  - object: apple
    ramp_slope: 0.4
    damping_per_s: 0.8668
    friction:
    - 0.5
    - 0.005
    - 0.007294
    path_rmse_catalogue_m: 0.296
    path_rmse_fitted_m: 0.019
  - object: dice
    ramp_slope: 0.4
    damping_per_s: 1.7833
    friction:
    - 0.4177
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0839
    path_rmse_fitted_m: 0.0069
  - object: cube
    ramp_slope: 0.4
    damping_per_s: 0.5262
    friction:
    - 0.4299
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0837
    path_rmse_fitted_m: 0.0119
  - object: puck
    ramp_slope: 0.4
    damping_per_s: 0.0
    friction:
    - 0.4079
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0765
    path_rmse_fitted_m: 0.0162
  - object: cylinder
    ramp_slope: 0.4
    damping_per_s: 0.4707
    friction:
    - 0.4558
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0113
    path_rmse_fitted_m: 0.0042
  cloth_carry:
    rmse_m: 0.01329
    rmse_nothing_moving_m: 0.02718
    lengths_searched_m:
    - 0.1
    - 0.5
    held_out_rmse_m:
      held-out random 0: 0.02617
      held-out random 1: 0.01856
      held-out random 2: 0.01172
    held_out_rmse_nothing_moving_m:
      held-out random 0: 0.02062
      held-out random 1: 0.02493
      held-out random 2: 0.01659
