"""The measured trade (``flowlight study``): the error measures, one module per section
of the report, and the report that puts them together.

- ``measures``: the error measures (convergence, model, radial fall-off, power fits).
- ``scenes``: the problem sizes of a run (:class:`Profile`, ``FULL``, ``QUICK``) and the
  synthetic scenes; ``timing``: seconds per iteration, iterations to a target error.
- One module per section, each a ``measure_*`` function that returns the section's
  figures (what ``results.json`` holds) and a ``markdown_*`` function (and for three a
  ``chart_*``) that writes them, from those figures alone: ``iterations``, ``kernels``,
  ``falloff``, ``self_weight``, ``resolution``, ``precision``, ``backends``,
  ``representation``, ``methods``, ``pareto``, ``bleeding``, ``reference``.
- ``formatting``: Markdown tables, numbers, charts to PNG.
- ``report``: runs the sections, writes ``results.json``, the charts and ``study.md``,
  and rebuilds the last two from a saved ``results.json``; the CLI's arguments.

May import: :mod:`flowlight.model`, :mod:`flowlight.io`, :mod:`flowlight.backends`,
:mod:`flowlight.solve`, :mod:`flowlight.light`, :mod:`flowlight.version`,
:mod:`flowlight.arguments`.
"""

from flowlight.study.report import add_arguments, markdown_report, rebuild_report, run, run_study
from flowlight.study.scenes import FULL, QUICK, Profile

__all__ = ["FULL", "QUICK", "Profile", "add_arguments", "markdown_report", "rebuild_report", "run", "run_study"]
