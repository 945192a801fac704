"""Target reaching (paper §IV-C): each object from a start in one module to a target in
another, within 0.03 m, on 2x2 and 3x3, in the timed and the closed-loop passing modes.

Start and target: 2x2 from (-0.30, 0.20) in M0 to (0.20, -0.30) in M3 (two transfers); 3x3
from (-0.55, 0.45) in M0 to (0.05, -0.05) in M4, the centre module (two transfers), so the
last hop and the positioning happen on a module with four neighbours.

Files: ``experiment.py`` (trials, one trial, report, summary), ``figure.py``.
"""

from mantagrid.experiments.target_reaching.experiment import EXPERIMENT, TargetReaching, task_for

__all__ = ["EXPERIMENT", "TargetReaching", "task_for"]
