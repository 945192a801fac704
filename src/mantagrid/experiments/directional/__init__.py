"""Directional passing (paper §IV-B, Fig. 5): the square M0→M2→M3→M1→M0, two cycles, with
center, left and right passing, for the sphere, the cube and the egg.

Size of a traced square (our definition): every boundary crossing the tracker sees is a
point on the shared edge of two modules; its distance from the central actuator A4 is the
half side of the square traced there. The table gives twice the mean distance over the
crossings of a run. A perfect centre pass gives 0.5 m (one pitch); ``left`` crosses nearer A4
(the paper's small square), ``right`` farther (the large square).

Files: ``experiment.py`` (trials, one trial, report), ``figure.py``.
"""

from mantagrid.experiments.directional.experiment import EXPERIMENT, Directional

__all__ = ["EXPERIMENT", "Directional"]
