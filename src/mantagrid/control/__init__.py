"""Pure controllers: numbers in, actuator commands out (no I/O, no MuJoCo).

- :mod:`.position`: the paper's geometric PID position controller and its gains;
- :mod:`.passing`: the passing rule (Algorithm 1), directions, timed schedules, retries;
- :mod:`.arbiter`: :class:`~.arbiter.ActuatorRequest` (what a writer wants for one step)
  and the shared-actuator arbiter (one writer per actuator);
- :mod:`.compensation`: the interference compensation strategies.

Imports numpy, ``layout``, ``errors`` and ``configuration`` only.
"""
