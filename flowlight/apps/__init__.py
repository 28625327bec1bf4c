"""The programs people run: the paint demo and the 3D view (each a subclass of the one
demo window, ``window.DemoWindow``, with its keys in one ``shortcuts`` table and the
window options and runner of ``desktop``), the benchmark, the lesson runner and the
helpers lessons call; ``command`` runs any of them with ``flowlight``'s error handling.

May import: every layer below the command line (model, io, backends, solve, light,
render, study, resources).
"""
