"""The actuator-board driver: the serial protocol, one board's link and commands, the bus.

- :mod:`.protocol`: the frames of ``firmware/PROTOCOL.md`` (CRC-8 lines, requests,
  replies, flags, units), pure Python, no port;
- :mod:`.link`: :class:`~.link.BoardLink`, the serial transport behind a ``Protocol``,
  lines read against deadlines, sequence numbers, retries, counters;
- :mod:`.board`: :class:`~.board.BoardConnection`, one board's commands (identify,
  configure, targets, state, homing, enable, stop) on its link;
- :mod:`.bus`: :class:`~.bus.ActuatorBus`, every board as one map actuator id -> height;
- :mod:`.config`: the board YAML (boards, axes, calibration, timeouts) as pydantic models.

Import rules: the standard library, :mod:`mantagrid.errors`, :mod:`mantagrid.layout`
(the config checks a grid's actuators), pydantic and pyyaml. pyserial is imported only
inside :func:`~.link.open_serial`, when a port is opened (a missing ``hardware`` extra is
a :class:`~mantagrid.errors.MissingExtraError` then, not at import); MuJoCo, the platform
backends, :mod:`mantagrid.mocap` and :mod:`mantagrid.testing` are never imported. The
hardware platform (:mod:`mantagrid.platform.hardware`) imports this package.
"""
