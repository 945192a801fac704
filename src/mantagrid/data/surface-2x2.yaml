inner_edge_sag_m: 0.019806258918355805
outer_edge_sag_m: 0.0014202894573023686
interior_sag_m: 0.0072664735171684616
edge_profile_exponent: 1.0
interior_profile_exponent: 1.0
stretch_gain: 130.0
slack_ratio: null
cross_stretch: 1.0
margin_m: 0.05
margin_droop: 2.0
contact_offset_m: 0.01
linear_damping_per_s:
  sphere: 0.0
  egg: 3.2910629300647734
  apple: 0.024844960121134844
  dice: 0.06504495004626673
  cube: 0.06504495004626673
  puck: 0.0
  cylinder: 0.260179800185067
default_linear_damping_per_s: 0.0
object_friction:
  sphere:
  - 0.5
  - 0.005
  - 0.0024838286302805578
  egg:
  - 0.5
  - 0.005
  - 0.01
  apple:
  - 0.5
  - 0.005
  - 0.003779034832610771
  dice:
  - 0.25521158844767344
  - 0.005
  - 0.002
  cube:
  - 0.2702865846695979
  - 0.005
  - 0.002
  puck:
  - 0.261309552514511
  - 0.005
  - 0.002
  cylinder:
  - 0.40787071530516567
  - 0.005
  - 0.002
provenance:
  made_by: mantagrid 0.4.0 `mantagrid surface calibrate --grid 2x2`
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
      kind: taut
      cells_per_module: 4
      margin_m: 0.1
      areal_density_kg_m2: 0.15
      young_pa: 500000.0
      poisson: 0.3
      thickness_m: 0.001
      damping: 0.01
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
  shape_rmse_m: 0.00637
  shape_rmse_bilinear_only_m: 0.01198
  shape_rmse_per_sample_m:
    level: 0.00286
    tilt x 0.15: 0.00584
    tilt y 0.10: 0.00492
    tilt diagonal: 0.00405
    saddle: 0.00343
    corner +0.20: 0.0125
    centre -0.15: 0.01003
    centre +0.15: 0.00953
    M0 plane tilt: 0.00338
    pass M0->M1: 0.00413
  shape_rmse_held_out_m:
    held-out random 0: 0.01175
    held-out random 1: 0.01571
    held-out random 2: 0.01053
  trajectories:
  - object: sphere
    ramp_slope: 0.4
    damping_per_s: 0.0
    friction:
    - 0.5
    - 0.005
    - 0.002484
    path_rmse_catalogue_m: 0.0673
    path_rmse_fitted_m: 0.0175
  - object: egg
    ramp_slope: 0.4
    damping_per_s: 3.2911
    friction:
    - 0.5
    - 0.005
    - 0.01
    path_rmse_catalogue_m: 0.0111
    path_rmse_fitted_m: 0.0083
  - object: apple
    ramp_slope: 0.4
    damping_per_s: 0.0248
    friction:
    - 0.5
    - 0.005
    - 0.003779
    path_rmse_catalogue_m: 0.1224
    path_rmse_fitted_m: 0.0188
  - object: dice
    ramp_slope: 0.4
    damping_per_s: 0.065
    friction:
    - 0.2552
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0209
    path_rmse_fitted_m: 0.007
  - object: cube
    ramp_slope: 0.4
    damping_per_s: 0.065
    friction:
    - 0.2703
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0569
    path_rmse_fitted_m: 0.0117
  - object: puck
    ramp_slope: 0.4
    damping_per_s: 0.0
    friction:
    - 0.2613
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0371
    path_rmse_fitted_m: 0.0124
  - object: cylinder
    ramp_slope: 0.4
    damping_per_s: 0.2602
    friction:
    - 0.4079
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0076
    path_rmse_fitted_m: 0.0064
