"""Multi-object manipulation (paper §IV-D) and beyond: conflict-free plans executed in
parallel on one simulated platform.

Cases: the paper's 2x2 (a disk on M0 to a target in M3, a sphere on M3 to a target in M1);
3x3 with two spheres (the paper's simulation); beyond the paper, 4x4 with four objects and
6x6 with eight (starts and targets drawn at random, seeded, in distinct modules, 5 cm off
the module centres). Reported per object: success, final error; per case: makespan.

Files: ``cases.py`` (the scenarios), ``experiment.py`` (trials, one trial, report).
"""

from mantagrid.experiments.multi_object.cases import CASES, case_tasks
from mantagrid.experiments.multi_object.experiment import EXPERIMENT, MultiObject

__all__ = ["CASES", "EXPERIMENT", "MultiObject", "case_tasks"]
