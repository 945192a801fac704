# Hardware configuration of a 2x2 platform: nine actuators A0..A8, one Arduino Uno each.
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
# A motion-capture section ("mocap:") may sit next to "boards:"; it is configured apart.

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
