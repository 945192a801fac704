"""Influence on a neighbouring module's object (paper §IV-E, Table II), and beyond 2x2.

A sphere is manipulated on an *active* module while a stationary object (sphere or puck)
rests near the centre of a *passive* module that shares one or two actuators with it (every
object within ``PLACEMENT_JITTER_M`` of its module's centre, drawn from the seed). Every
control step the active program's request is taken, a compensation strategy
(:mod:`mantagrid.control.compensation`) fills in the passive modules' free actuators, and
the merged commands go to the platform. See ``docs/interference.md``.

Scenarios on 2x2 (the paper's Fig. "spatial configurations"):

* ``target_adjacent`` (a): target reaching on M0, a tour of the module's axes
  (:data:`TARGET_TOUR`: 0.1 m from the centre towards M2, back, 0.1 m towards M1, back);
  passive object on M2 (shares A3, A4).
* ``target_diagonal`` (b): the same, passive object on M3 (shares A4); no paper strategy.

  Why a tour along the axes: a tilt along an axis moves both shared actuators of the
  edge-adjacent module and one of the diagonal module's, so on planar (bilinear) modules the
  adjacent passive centre gets sqrt(2) times the diagonal one's slope. A reach along the
  diagonal towards A4 (our first design) moves A4 alone, and gives both passive modules the
  same slope by symmetry: it cannot show the difference the paper reports.
* ``passing_perpendicular`` (c): the sphere is passed M0 → M1 (timed, the paper's
  Algorithm 1, through the reach program: pass, settle, position control in M1); passive on
  M2. The pass raises A0, A3 and lowers A1, A4: one shared actuator of M2 rises.
* ``passing_opposite`` (d): the sphere is passed "outward from M0", away from M2 (+y, off
  the 2x2 grid) by an open-loop slope (:func:`slope_program`): A3, A4 (both shared with M2)
  rise by ``h_raise``, A0, A1 fall by ``h_raise`` (the sphere's schedule, 0.05 m, 0.9 s,
  settle 3 s); passive on M2.
* ``passing_perpendicular_h0.10`` and ``passing_opposite_h0.15``: open-loop slopes as in (c)
  and (d) at 0.10 and 0.15 m, where our fabric starts to show the interference.
* ``target_adjacent_far`` / ``target_diagonal_far``: the tour at 0.18 m from the centre.
* ``still_adjacent`` / ``still_diagonal``: nothing moves for ``STILL_S`` (the noise floor).

Every trial holds the platform level for ``SETTLE_S`` after placing the objects; the
measurement and the active programs start after it.

Strategies per scenario: ``none``, the paper's (``stabilise`` for target reaching, ``mirror``
perpendicular, ``full-mirror`` and ``half-mirror`` opposite; applied to the passive
object's module only, as the paper does) and ``level`` (ours, on every module sharing an
actuator with an active one, the occupied module weighted). Three repeats (seeds) each, for
the sphere and the puck.

Beyond 2x2 (without ``--quick``, or with ``--grid 3x3`` / ``--grid 1x4``; one seed):

* ``3x3``: a passive sphere on the centre module M4 while each edge neighbour (M1, M3, M5,
  M7) reaches 0.1 m towards M4; two at once: M1 and M7 towards M4, M1 and M7 the same way
  (tilting M4, which then has no free actuator), M1 and M3 towards M4; ``none`` and
  ``level``.
* ``1x4``: attenuation with distance: target reaching on M0 (0.1 m towards M1), and a 0.10 m
  slope out of M0 (away from M1), with passive spheres on M1, M2 and M3 (1, 2, 3 modules
  away); ``none``, ``level``, ``level`` with ``rings=2`` and with ``rings=2, contain``.

Metrics of a passive object, from its true (simulated) position ``p(t)`` at every control
step of the manipulation (from its start to the end of the active program, at most the
scenario's ``max_sim_s``), with ``d(t) = |p(t) - p(0)|`` in the plane:

* ``rmse``: ``sqrt(mean d(t)^2)`` (the paper's RMSE_xy, "average displacement over the
  manipulation duration");
* ``d_max``: ``max d(t)``; ``d_final``: ``d`` at the last step (drift left when the
  manipulation ends);
* ``lost``: it left its module at some step (``off_platform``: it left the workspace; its
  metrics are then not counted in the means);
* ``ΔRMSE``: ``100 (RMSE_none - RMSE_strategy) / RMSE_none`` on the means over repeats.

Files: ``scenarios.py`` (the scenarios, strategies and constants), ``programs.py`` (the
active programs), ``trial.py`` (one trial through the episode loop: placement, settle,
compensation, the true passive tracks), ``metrics.py``, ``tables.py``, ``comparison.py``
(the paper's trends checked in words), ``figures.py``, ``experiment.py`` (the protocol).
"""

from mantagrid.experiments.interference.experiment import EXPERIMENT, Interference
from mantagrid.experiments.interference.metrics import displacement_metrics, summarise
from mantagrid.experiments.interference.programs import covered_modules, slope_program
from mantagrid.experiments.interference.scenarios import (
    SCENARIOS,
    STRATEGY_CHOICES,
    ActiveTask,
    Scenario,
    definition,
)
from mantagrid.experiments.interference.trial import run_trial

__all__ = [
    "EXPERIMENT",
    "SCENARIOS",
    "STRATEGY_CHOICES",
    "ActiveTask",
    "Interference",
    "Scenario",
    "covered_modules",
    "definition",
    "displacement_metrics",
    "run_trial",
    "slope_program",
    "summarise",
]
