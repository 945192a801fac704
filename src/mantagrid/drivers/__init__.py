"""The actuator-board driver: the serial protocol, one board's connection, the bus."""
