"""``mantagrid reproduce``: every experiment of the paper in one resumable run, and one
report that checks the paper's claims, claim by claim.

Files: ``claims.py`` and ``interference_claims.py`` (the claims as data: statement, the
paper's value, the part and rows that judge it, the decision), ``rules.py`` and
``interference_rules.py`` (the pure decisions), ``plan.py`` (the parts: one experiment
each, with its options or its quick subset), ``run.py`` (the parts through the experiment
runner, resumable, with progress), ``report.py`` (``report.md`` and ``report.html``).
``docs/reproduce.md``.

Imports: experiments, runtime, recording, plotting (rank 9, like experiments).
"""

from mantagrid.reproduce.claims import Claim, ClaimResult, claims, judge_all
from mantagrid.reproduce.rules import Judgement

__all__ = ["Claim", "ClaimResult", "Judgement", "claims", "judge_all"]
