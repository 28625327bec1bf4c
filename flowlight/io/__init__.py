"""Files in and out: images (OpenImageIO), scene files, atomic writes, built-in scenes,
and the notebook pictures (``notebook.draw_picture``, the drawer of ``model.display``).

May import: :mod:`flowlight.model`. Nothing here runs a simulation or knows an engine.
"""
