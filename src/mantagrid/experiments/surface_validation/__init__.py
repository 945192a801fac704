"""Validation of the surface backend against the fabric backend: the same scenarios on both.

Suites (2x2, the geometry the shipped parameters were calibrated on):

- ``passing``: every catalogue object from the centre of M0 to the centre of M1 (across a
  vertical boundary) and of M2 (across a horizontal one), in closed-loop and timed passing;
  the outcome compared is the module the object ends in (``off`` when it left the platform).
- ``reach``: the target-reaching task (M0 to M3, closed loop) for every object: success,
  final error, time.
- ``interference``: the paper's four 2x2 interference scenarios without compensation, with
  the sphere and the puck passive: the passive object's RMSE_xy.

Every trial is one row (``backend`` = fabric or surface) and records its wall time, so the
suite also measures the speed-up. ``mantagrid surface validate`` runs it.

Files: ``cases.py`` (the cases and trials), ``suites.py`` (one trial of each suite),
``analysis.py`` (tables, verdicts), ``figure.py``, ``experiment.py`` (the protocol).
"""

from mantagrid.experiments.surface_validation.experiment import EXPERIMENT, SurfaceValidation

__all__ = ["EXPERIMENT", "SurfaceValidation"]
