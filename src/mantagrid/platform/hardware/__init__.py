"""The real platform behind the Platform contract: actuator boards and motion capture.

- :mod:`.platform`: :class:`~.platform.HardwarePlatform` (reset, apply, faults, safe stop);
- :mod:`.config`: the platform YAML (the boards, ``mocap`` and ``platform`` sections);
- :mod:`.monitors`: link and tracking faults turned into platform events;
- :mod:`.pacing`: wall-clock pacing of the control loop and what it achieved;
- :mod:`.check`: :func:`~.check.check_rig`, what ``mantagrid hw check`` reports.

This package is only the adapter: the board driver is :mod:`mantagrid.drivers`, the
motion capture :mod:`mantagrid.mocap`, the harnesses of the emulated tests
:mod:`mantagrid.testing`.

Import rules: :mod:`mantagrid.platform.base`, :mod:`mantagrid.drivers`,
:mod:`mantagrid.mocap`, :mod:`mantagrid.layout`, :mod:`mantagrid.errors`, numpy and
pydantic; never MuJoCo, the other backends or :mod:`mantagrid.testing`. pyserial only
through the drivers (lazily, when a port opens).
"""
