"""Calibrating one model against another (slow: it runs simulations).

- :mod:`~mantagrid.calibration.surface`: fits the reduced-order surface backend's shape
  and per-object contact parameters to the MuJoCo fabric (``mantagrid surface calibrate``).

Imports the backends it runs (``platform.fabric``, ``platform.surface``) and the pure
``surface`` model; nothing in the backends imports calibration.
"""
