"""Light beyond the flow: the grid traversal (optical depth along a segment), direct
light and bounce, the frame loop that feeds them to a simulation, the physically based
reference, sampling the volume (the normal rule), and the fixed-function eight-light
reconstruction.

What this layer needs of a simulation is declared once, ``protocol.SimulationLike``;
its part of each model (the lit faces' injection, the read-out) is ``models.LIGHT_PARTS``.

May import: :mod:`flowlight.model`, :mod:`flowlight.solve` (the frame loop drives a
``Simulation``).
"""
