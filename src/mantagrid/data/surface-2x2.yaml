inner_edge_sag_m: 0.013789181333684812
outer_edge_sag_m: 0.0032862513159360226
interior_sag_m: 0.011670016146937445
edge_profile_exponent: 1.0
interior_profile_exponent: 1.0
stretch_gain: 90.0
cross_stretch: 1.0
margin_m: 0.05
margin_droop: 2.0
contact_offset_m: 0.01
linear_damping_per_s:
  sphere: 0.0
  egg: 8.0
  apple: 0.06504495004626673
  dice: 0.4860247099318616
  cube: 0.17028989001766537
  puck: 0.17028989001766537
  cylinder: 0.0
default_linear_damping_per_s: 0.0
object_friction:
  sphere:
  - 0.5
  - 0.005
  - 0.0024311108898790804
  egg:
  - 0.5
  - 0.005
  - 0.01
  apple:
  - 0.5
  - 0.005
  - 0.0038609818051257203
  dice:
  - 0.24911362438083595
  - 0.005
  - 0.002
  cube:
  - 0.28104297875914824
  - 0.005
  - 0.002
  puck:
  - 0.27871376374779183
  - 0.005
  - 0.002
  cylinder:
  - 0.4101999303165221
  - 0.005
  - 0.002
provenance:
  made_by: mantagrid 0.3.0 `mantagrid surface calibrate --grid 2x2`
  reference: the MuJoCo fabric backend (FabricPlatform, default config; then called SimPlatform)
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
  shape_rmse_m: 0.00688
  shape_rmse_bilinear_only_m: 0.01198
  shape_rmse_per_sample_m:
    level: 0.0053
    tilt x 0.15: 0.00512
    tilt y 0.10: 0.00408
    tilt diagonal: 0.0035
    saddle: 0.00407
    corner +0.20: 0.01327
    centre -0.15: 0.00907
    centre +0.15: 0.01044
    M0 plane tilt: 0.00498
    pass M0->M1: 0.00451
  shape_rmse_held_out_m:
    held-out random 0: 0.01234
    held-out random 1: 0.01536
    held-out random 2: 0.01154
  trajectories:
  - object: sphere
    ramp_slope: 0.4
    damping_per_s: 0.0
    friction:
    - 0.5
    - 0.005
    - 0.002431
    path_rmse_catalogue_m: 0.0536
    path_rmse_fitted_m: 0.0162
  - object: egg
    ramp_slope: 0.4
    damping_per_s: 8.0
    friction:
    - 0.5
    - 0.005
    - 0.01
    path_rmse_catalogue_m: 0.0105
    path_rmse_fitted_m: 0.0082
  - object: apple
    ramp_slope: 0.4
    damping_per_s: 0.065
    friction:
    - 0.5
    - 0.005
    - 0.003861
    path_rmse_catalogue_m: 0.116
    path_rmse_fitted_m: 0.019
  - object: dice
    ramp_slope: 0.4
    damping_per_s: 0.486
    friction:
    - 0.2491
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0328
    path_rmse_fitted_m: 0.0107
  - object: cube
    ramp_slope: 0.4
    damping_per_s: 0.1703
    friction:
    - 0.281
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0786
    path_rmse_fitted_m: 0.0175
  - object: puck
    ramp_slope: 0.4
    damping_per_s: 0.1703
    friction:
    - 0.2787
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0672
    path_rmse_fitted_m: 0.014
  - object: cylinder
    ramp_slope: 0.4
    damping_per_s: 0.0
    friction:
    - 0.4102
    - 0.005
    - 0.002
    path_rmse_catalogue_m: 0.0068
    path_rmse_fitted_m: 0.0058
