"""Pure controllers: numbers in, actuator commands out (no I/O, no MuJoCo)."""
