"""Object passing (paper §IV-A, Fig. 4): each object from the centre of M0 to M2 and back,
three trials; the repeatability of the path.

Positional deviation (our definition; the paper reports it "within 0.03 m" without one):
each leg's tracked path (M0→M2, then M2→M0) is resampled at 50 points equally spaced in arc
length; the mean path over the trials is taken point by point; the deviation of a trial is
the mean distance of its points from the mean path; the table gives the mean over trials and
legs. Trials differ by the seed of the controller's dither.

Files: ``experiment.py`` (trials, one trial, report), ``metrics.py``, ``figure.py``.
"""

from mantagrid.experiments.passing.experiment import EXPERIMENT, Passing
from mantagrid.experiments.passing.metrics import positional_deviation, resample

__all__ = ["EXPERIMENT", "Passing", "positional_deviation", "resample"]
