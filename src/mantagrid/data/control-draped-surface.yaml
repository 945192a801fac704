# The reach executor's tuning for the draped sheet's SURFACE backend (mantagrid.runtime.tuning,
# BACKEND_TUNINGS): applied over control-draped.yaml (the fabric's), nested keys merged, so
# it names only what differs. Derived in 0.8 on the surface's reach suite
# (`mantagrid experiment reach-suite --backend surface`, tasks of seed 2026) and checked on a
# second draw of 100 tasks (seed 7) it was not derived on; docs/control.md, "The surface
# backend's tuning". Every value is the same for every object, as in the fabric's tuning.
tuning:
  # 0.9: once an object has settled within the success radius (0.03 m), go on positioning it
  # towards 0.02 m (the control issue's median error) for at most 5 s; it stops once the
  # object drifts 5 mm further than it settled (ReachConfig.refine). Aiming at 0.015 m lost
  # one task per draw of 100 (docs/control.md, "Refining").
  refine:
    aim_m: 0.02
    max_time_s: 5.0
  object_gains:
    # - max_tilt_rad 0.6747 = atan(2 * 0.2 m stroke / 0.5 m pitch), the platform's own
    #   limit (the fabric's 20 deg held every target more than ~0.11 m from a module's
    #   centre out of reach: all 49 failures of 0.7's suite were such targets);
    # - well_shift_m_per_rad 0.466: the surface's own well, not the slack cloth's geometry
    #   (0.301): mantagrid.surface.well.well_shift_per_rad(default_params()) (a test keeps
    #   the two equal);
    # - dither_m 0.006 (0.002): the paper's alpha; the surface's dents (rolling and static
    #   friction fitted to the fabric's) hold an object on slopes up to ~15 deg, and a
    #   larger dither shakes it free;
    # - well_curve: the same well under larger tilts, where it moves faster than linearly
    #   (mantagrid.surface.well.well_bottom_offset(default_params(), tilt) at 0.05 .. 0.4
    #   rad; a test keeps the two equal): the linear feedforward put the well past the edge
    #   for targets 0.18-0.2 m off centre and lost 4 of 100 objects; the curve loses none;
    # - twist_curve (0.9): no plane tilt puts the well more than 0.135 m from the centre on
    #   both axes (towards a corner); twisting the module as well (the target's diagonal
    #   down, the other up) does: mantagrid.surface.well.twist_curve(default_params(),
    #   0.6747, (0.025, 0.05, 0.075, 0.1, 0.125, 0.15)) (a test keeps the two equal). 15 of
    #   0.8's 16 failures on the suite were such targets; with the twist 95 of 100 reached.
    sphere: &surface
      max_tilt_rad: 0.6747
      well_shift_m_per_rad: 0.466
      dither_m: 0.006
      twist_curve: [[0.1347, 0.0], [0.1403, 0.025], [0.1471, 0.05], [0.1558, 0.075], [0.1672, 0.1], [0.1828, 0.125], [0.2065, 0.15]]
      well_curve: [[0.05, 0.0234], [0.1, 0.0471], [0.15, 0.0718], [0.2, 0.098], [0.25, 0.1263], [0.3, 0.158], [0.35, 0.1947], [0.4, 0.2392]]
    apple: *surface
    egg: *surface
    cylinder: *surface
    cube: *surface
    puck: *surface
    dice: *surface
