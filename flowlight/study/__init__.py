"""The measured trade (``flowlight study``): the error measures, one module per section
of the report, and the report that puts them together.

May import: :mod:`flowlight.model`, :mod:`flowlight.io`, :mod:`flowlight.backends`,
:mod:`flowlight.solve`, :mod:`flowlight.light`.
"""

from flowlight.study.report import FULL, QUICK, Profile, add_arguments, run, run_study

__all__ = ["FULL", "QUICK", "Profile", "add_arguments", "run", "run_study"]
