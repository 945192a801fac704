"""The randomized reach suite (the control issue's yardstick): tasks drawn from a seed over
grids 1x1 to 6x6, catalogue and custom objects, starts anywhere in a module and targets at
least 5 cm inside one; each one reach (closed loop by default) on the backend asked for.

``mantagrid experiment reach-suite [--quick] [--repeats N] [--grid RxC] [--backend B]
[--jobs 2]`` (``benchmarks/reach_suite.py`` prints the same figures). Files: ``tasks.py``
(the drawing, pure), ``summary.py`` (the figures, pure), ``experiment.py``.
"""

from mantagrid.experiments.reach_suite.experiment import EXPERIMENT, ReachSuite

__all__ = ["EXPERIMENT", "ReachSuite"]
