# Provenance: transcribed from the paper in the mantagrid design folder (shared/paper/000_d83efa3816f8a030.txt)
# by the mantagrid developers; copied here from shared/data/paper-reference.yaml so the package stands alone.
# The numbers are the paper's published results (facts, quoted for comparison); the file is MIT like the package.
# Reference values from the paper (../paper/000_d83efa3816f8a030.txt), transcribed for
# experiments that print "ours beside the paper's". Units: metres, grams, centimetres as marked.
# Hardware results on the 2x2 prototype unless noted.

platform:
  actuator_pitch_m: 0.5
  stroke_m: [-0.2, 0.2]          # simulation range; hardware stroke is 0.4 m
  rest_height_m: 0.7             # hardware
  fabric_m: [1.2, 1.2]           # 2x2 prototype; 0.6 x 0.6 m section per module
  control_hz: 10
  sim_hz: 1000
  tracking_hz: 120               # OptiTrack, up to
  reference_height_z0_m: 1.5     # plane reference in the position controller
  max_tilt_deg: 38
  actuators_for_grid: "(n+1)^2 shared vs 4n^2 independent; 2x2: 9 vs 16 (44% fewer)"

objects:                         # Table I
  sphere:   {mass_g: 32,    size_cm: "diameter 4.5",            made: molding}
  cube:     {mass_g: 31,    size_cm: "4.2 x 4.2 x 4.2",         made: FDM 3D printing}
  disk:     {mass_g: 26,    size_cm: "diameter 7, thickness 2.5", made: FDM 3D printing, also_called: puck}
  apple:    {mass_g: 120.4, size_cm: "diameter 5-7"}
  cylinder: {mass_g: 71.3,  size_cm: "diameter 3, height 13",   made: hand-sanitizer spray bottle}
  egg:      {mass_g: 61.2,  size_cm: "diameter 4.1-6.2"}
  dice:     {mass_g: 5,     size_cm: "1.5 x 1.5 x 1.5",         made: molding}

experiments:
  passing:                       # M0 centre -> M2 -> M0, 3 trials, objects of Fig. 4
    objects: [apple, sphere, dice, puck, cylinder, cube]
    mean_positional_deviation_m: {max: 0.03}
    notes: "spherical objects roll consistently; disk slides repeatably; cube rolls in several discrete steps; dice single steps; cylinder rolls or slides by orientation"
  directional:                   # square M0->M2->M3->M1 (anticlockwise), 2 cycles
    objects: [sphere, cube, egg]
    claim: "sphere and egg trace three distinguishable squares (center/normal, left/small, right/large); cube mostly follows the central path"
    raising_central_actuator_A4: larger square
    raising_outer_actuator: smaller square
  target_reaching:
    objects: [sphere, cube, disk, apple, cylinder, egg, dice]
    threshold_m: 0.03
    success: all
    mean_error_m: {max: 0.02}
    notes: "egg and cylinder needed corrective zig-zags; spheres smoother"
  multi_object:
    hardware_2x2: {objects: [sphere, disk], start: {sphere: M3, disk: M0}, target_module: {sphere: M1, disk: M3}, threshold_m: 0.03, success: both}
    simulation_3x3: {objects: [sphere, sphere], success: both, threshold_m: 0.03}

interference:                    # Table II; displacement of the passive (stationary) object, metres
  repeats: 3
  stabilise_height_m_hardware: 0.35   # passive module's non-shared actuators, on the 0-0.4 m hardware stroke
  rows:
    - {scenario: target_adjacent, object: sphere, none: {rmse: 0.217, d_max: 0.460, d_final: 0.461}, compensated: {rmse: 0.047, d_max: 0.078, d_final: 0.050}, delta_rmse_pct: 78}
    - {scenario: target_adjacent, object: puck,   none: {rmse: 0.064, d_max: 0.076, d_final: 0.066}, compensated: {rmse: 0.026, d_max: 0.040, d_final: 0.027}, delta_rmse_pct: 59}
    - {scenario: target_diagonal, object: sphere, none: {rmse: 0.031, d_max: 0.058, d_final: 0.032}, compensated: null, delta_rmse_pct: base}
    - {scenario: target_diagonal, object: puck,   none: {rmse: 0.035, d_max: 0.044, d_final: 0.036}, compensated: null, delta_rmse_pct: base}
    - {scenario: passing_perpendicular, object: sphere, none: {rmse: 0.044, d_max: 0.065, d_final: 0.039}, compensated: {rmse: 0.031, d_max: 0.044, d_final: 0.042}, delta_rmse_pct: 30}
    - {scenario: passing_perpendicular, object: puck,   none: {rmse: 0.057, d_max: 0.148, d_final: 0.143}, compensated: {rmse: 0.022, d_max: 0.036, d_final: 0.025}, delta_rmse_pct: 61}
    - {scenario: passing_opposite, object: sphere, none: lost, compensated: {rmse: 0.015, d_max: 0.030, d_final: 0.030}, half_mirror_rmse: 0.033}
    - {scenario: passing_opposite, object: puck,   none: lost, compensated: {rmse: 0.009, d_max: 0.018, d_final: 0.012}, half_mirror_rmse: 0.026}
  claims:
    - "interference scales with the number of active shared actuators"
    - "spheres are more sensitive during target reaching; flat objects drift more permanently during passing"
    - "compensation reduces RMSE_xy by 30-78% across configurations"
    - "perturbations attenuate across shared boundaries and become negligible after two to three modules (discussion, predicted)"
