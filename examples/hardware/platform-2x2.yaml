# Platform configuration of a 2x2 platform: nine actuators A0..A8, one Arduino Uno each,
# objects tracked by OptiTrack Motive. One file holds everything: the boards (boards,
# timeouts, watchdog_s, poll_rate_hz: docs/hardware/actuators.md), the motion capture
# (mocap: docs/hardware/mocap.md) and the platform settings (platform:
# docs/hardware/platform.md). Check the rig with
#   mantagrid hw check --config examples/hardware/platform-2x2.yaml
# and run a task with
#   mantagrid reach --backend hardware --config examples/hardware/platform-2x2.yaml ...
#
# Actuator ids are row-major from the top-left corner of the top view (mantagrid.layout):
#
#   A0 --- A1 --- A2
#   |  M0  |  M1  |
#   A3 --- A4 --- A5
#   |  M2  |  M3  |
#   A6 --- A7 --- A8
#
# Each board carries its id in EEPROM (set once with the SETID command, see
# firmware/PROTOCOL.md); the driver refuses a board whose id differs from the one below,
# so swapped cables are caught. /dev/ttyACM* numbers follow the plug-in order: the stable
# names under /dev/serial/by-id/ are a safer choice on a real rig.
#
# Per axis (defaults shown on A0): metres_per_rev and direction are the firmware's
# calibration (sent with CAL at connect); a carriage position p (metres above the bottom
# end stop, 0..0.4) is the platform height p + offset_m; soft_limits_m bound p.

boards:
  - id: A0
    port: /dev/ttyACM0
    baud: 115200
    resets_on_open: true
    axes:
      0:
        actuator: 0
        metres_per_rev: 0.04
        direction: 1
        offset_m: -0.2
        soft_limits_m: [0.005, 0.395]
  - id: A1
    port: /dev/ttyACM1
    axes:
      0: {actuator: 1}
  - id: A2
    port: /dev/ttyACM2
    axes:
      0: {actuator: 2}
  - id: A3
    port: /dev/ttyACM3
    axes:
      0: {actuator: 3}
  - id: A4
    port: /dev/ttyACM4
    axes:
      0: {actuator: 4}
  - id: A5
    port: /dev/ttyACM5
    axes:
      0: {actuator: 5}
  - id: A6
    port: /dev/ttyACM6
    axes:
      0: {actuator: 6}
  - id: A7
    port: /dev/ttyACM7
    axes:
      0: {actuator: 7}
  - id: A8
    port: /dev/ttyACM8
    axes:
      0: {actuator: 8}

timeouts:
  ready_s: 3.0     # an Uno resets when its port opens; READY comes after the bootloader
  reply_s: 0.25    # one reply (a round trip takes about 5 ms at 115200 baud)
  retries: 2       # extra attempts after a timeout or a damaged frame

watchdog_s: 0.5    # a board stops moving when it hears nothing for this long
poll_rate_hz: 20   # how often the platform reads the boards (>= 2 / watchdog_s)

mocap:
  server_address: 192.168.1.10   # the Motive PC
  local_address: 192.168.1.20    # this PC's interface on the capture network
  command_port: 1510             # Motive's defaults
  data_port: 1511
  multicast_group: 239.255.42.99 # Motive "Multicast"; leave out (null) for "Unicast"
  natnet_version: null           # null: the version the server announces
  objects:                       # scene object name -> rigid body id (or its Motive name)
    sphere: 1
    cube: 2
    puck: "Puck"
  calibration:                   # mocap -> platform: p = scale * rotation @ m + translation_m
    rotation: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]   # Motive Y up -> platform Z up
    scale: 1.0                   # 0.001 if Motive streams millimetres
    translation_m: [0.0, 0.0, 0.0]                 # platform position of the mocap origin
  staleness_limit_s: 0.05        # a pose older than this is invalid
  connect_timeout_s: 2.0
  first_frame_timeout_s: 2.0

platform:
  grid: 2x2
  pitch_m: 0.5
  rest_height_m: 0.7
  control_period_s: 0.1          # one apply(): send heights, wait, read heights and poses
  pace: true                     # hold each period on the wall clock (false: tests only)
  overrun_tolerance_s: 0.01      # later than this is a control_overrun event
  homing: stall                  # stall (sensorless, at connect) | zero | none
  zero_position_m: 0.0           # homing: zero - where every carriage sits at connect
  homing_timeout_s: 30.0
  level_tolerance_m: 0.002       # reset: every actuator within 2 mm of rest ...
  level_timeout_s: 10.0          # ... within this long
  tracking_timeout_s: 1.0        # reset: every scene object tracked within this long
  start_tolerance_m: 0.05        # reset: start_mismatch event beyond this from the scene
