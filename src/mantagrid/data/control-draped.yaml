# The reach executor's tuning for the draped sheet (mantagrid.runtime.tuning).
# A partial ReachConfig applied over the code's defaults (which are the taut sheet's).
# Derived on src/mantagrid/data/fabric-draped-fitted.yaml (the sheet fitted to the paper's
# Table II, 8 cells per module), MuJoCo 4.0.0; how each value was found: docs/control.md,
# "The draped sheet's tuning".
tuning:
  # `mantagrid experiment passing-schedules --repeats 1 --fabric-config
  # src/mantagrid/data/fabric-draped-fitted.yaml` (docs/results/draped-calibrated/
  # passing-schedules): the first rung of Algorithm 1's ladder from 0.05 m / 0.9 s at which
  # both edges of M0 arrived. The cylinder has no such rung (the last, 0.2 m / 3 s,
  # arrives on one edge of two): its entry is that rung.
  schedules:
    apple: {h_raise_m: 0.1428, t_raise_s: 2.197, t_settle_s: 3.0}
    cube: {h_raise_m: 0.1099, t_raise_s: 1.758, t_settle_s: 3.0}
    cylinder: {h_raise_m: 0.2, t_raise_s: 3.0, t_settle_s: 3.0}
    dice: {h_raise_m: 0.1428, t_raise_s: 2.197, t_settle_s: 3.0}
    egg: {h_raise_m: 0.1428, t_raise_s: 2.197, t_settle_s: 3.0}
    puck: {h_raise_m: 0.1099, t_raise_s: 1.758, t_settle_s: 3.0}
    sphere: {h_raise_m: 0.1099, t_raise_s: 1.758, t_settle_s: 3.0}
  # The well is a spring of its own and the first response to a tilt is briefly the wrong
  # way (the cloth is drawn towards a rising actuator before the object rolls downhill):
  # the taut sheet's kp 1.2-1.4 rad/m limit-cycles at +-2-6 cm about a module's centre
  # here. A low kp with the integral doing the holding settles; the integral needs more
  # room (25 deg) to hold an object off the well's bottom.
  # Off a module's centre the object must sit off the well's bottom, and the integral alone
  # took too long to get there (or orbited the target at the full tilt): the tilt that moves
  # the well's bottom under the target is fed forward. It comes from the geometry of a point
  # load on a slack cloth, nothing fitted: well_shift_per_rad(slack 1.3, span 0.5 m) = 0.3010
  # m of shift per radian (mantagrid.control.position; a test keeps the two equal).
  object_gains:
    sphere: &gentle {kp: 0.3, ki: 0.6, kd: 0.4, integral_limit_rad: 0.4363, max_tilt_rad: 0.3491, well_shift_m_per_rad: 0.3010}
    apple: *gentle
    egg: *gentle
    cylinder: *gentle
    cube: *gentle
    puck: *gentle
    dice: *gentle
  # The closed-loop transfer: the taut sheet's 0.12 m slope and 0.15 m/s pass speed stop
  # the object on the well's rim (it halves the slope as the object speeds up, and the
  # object rolls back); here the slope starts at 0.16 m, the pass speed is 0.3 m/s and the
  # destination continues the slope (far side -h, the timed rule's).
  closed_loop:
    h_raise_m: 0.16
    pass_speed_mps: 0.3
    far_side_fraction: 1.0
