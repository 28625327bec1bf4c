"""The programs people run: the paint demo, the benchmark, the lesson runner and the
helpers lessons call.

May import: every layer below the command line (model, io, backends, solve, light,
render, study, resources).
"""
