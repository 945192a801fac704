"""``passing-schedules``: the timed passing schedules of a sheet, derived with Algorithm 1.

The paper's Algorithm 1 starts a pass from a preferred ``h_raise``/``t_raise`` and, while the
object does not arrive, raises both. Its attempts form a ladder (:func:`ladder`): from a
common base (0.05 m, 0.9 s, the taut sheet's sphere schedule) each rung grows ``h_raise`` by
``RetryPolicy.h_growth`` and ``t_raise`` by ``t_growth``, capped at the stroke and
``t_raise_max_s``. This experiment runs every rung as a single attempt (centre the object
within a few centimetres, raise, hold, level, settle) for every object, for both edges of
M0 on 2x2 (the object meets the boundary with each of its sides) and for starts jittered in
the disc the centring leaves. An object's derived schedule is the first rung at which every
attempt arrived (:func:`derive`): the attempt Algorithm 1, started at the base, first
succeeds with from any of those starts. Rungs past it are reported too, so the table also
shows where a slope overshoots.

Files: ``ladder.py`` (the rungs and the derivation rule, pure), ``experiment.py``.
"""

from mantagrid.experiments.schedules.experiment import EXPERIMENT, PassingSchedules
from mantagrid.experiments.schedules.ladder import BASE_SCHEDULE, derive, ladder

__all__ = ["BASE_SCHEDULE", "EXPERIMENT", "PassingSchedules", "derive", "ladder"]
