"""Sphinx configuration of flowlight's documentation site (``make docs``).

Read by ``scripts/docs_site.py``, which lays out the sources it builds from (the
README as the front page, ``docs/*.md`` as they are, the executed lessons as
notebooks) and runs Sphinx on them with this folder as the configuration
directory. MyST-NB reads the Markdown (as MyST) and the executed notebooks without
running them again (``nb_execution_mode = "off"``): the builder executed them. Nothing
here reaches the network: no intersphinx, no theme or script from a CDN.
"""

project = "flowlight"
author = "The flowlight developers"
root_doc = "index"
extensions = ["myst_nb"]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["docs/site/**", ".doctrees", "**/.ipynb_checkpoints"]

# The lessons come executed; an output that cannot be shown on a page is an error.
nb_execution_mode = "off"
nb_merge_streams = True
myst_heading_anchors = 3  # [text](page.md#a-heading) links, as on a Git forge

html_theme = "furo"
html_title = "flowlight"
html_copy_source = False
html_show_sourcelink = False
html_show_sphinx = False

# The architecture's mermaid diagram stays a code block (a renderer would load
# mermaid.js from a CDN); Pygments has no lexer for it.
suppress_warnings = ["misc.highlighting_failure"]

# The front page lists every page: the docs, a user's first (a page not named here comes
# after those named, by name), then the lessons.
FIRST = ["usage", "teachers", "scenes", "paint", "view", "render", "bounce", "lpv", "study", "benchmarks",
         "opencl", "gl", "device", "extremes", "reliability", "architecture", "DESIGN"]
_TOCTREES = """

```{{toctree}}
:hidden:
:caption: Documentation

{docs}
```

## The lessons, executed

Each lesson run top to bottom, with every figure it draws.

```{{toctree}}
:caption: The lessons, executed
:glob:
:titlesonly:

lessons/*
```
"""


def _add_toctrees(app, docname, source):
    if docname == root_doc:
        there = {p.stem for p in (app.srcdir / "docs").glob("*.md")}
        pages = [n for n in FIRST if n in there] + sorted(there - set(FIRST))
        source[0] += _TOCTREES.format(docs="\n".join(f"docs/{n}" for n in pages))


def setup(app):
    app.connect("source-read", _add_toctrees)
