"""Studies of the fabric itself: its response to a neighbour's tilt (old sheet and new) and
its convergence in the mesh resolution.

``fabric-response``: a passive sphere's and puck's RMSE_xy on M2 against the amplitude of
M0 tilting about its boundary with M2, on the taut sheet and the draped one (graded or a
threshold?). ``fabric-convergence``: sag, the tilt that moves a resting object, the passive
sphere's RMSE in the adjacent target-reaching scenario and the time of a timed pass at 4, 8,
12 and 16 cells per module, and the resolution chosen from them.
"""

from mantagrid.experiments.fabric.convergence import CONVERGENCE
from mantagrid.experiments.fabric.response import RESPONSE

__all__ = ["CONVERGENCE", "RESPONSE"]
