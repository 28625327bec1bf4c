"""Files in and out: images (OpenImageIO), scene files, atomic writes, built-in scenes.

May import: :mod:`flowlight.model`. Nothing here runs a simulation or knows an engine.
"""
