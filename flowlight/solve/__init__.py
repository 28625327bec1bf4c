"""Driving an engine towards the steady state: ``Simulation`` (run, run_to, edits, the
resident frame it owns), the stop rule once (``convergence.ConvergenceMonitor``) and
multigrid cycles around any backend's own iteration.

May import: :mod:`flowlight.model`, :mod:`flowlight.backends`.
"""

from flowlight.solve.simulation import Model, RunResult, Simulation

__all__ = ["Model", "RunResult", "Simulation"]
