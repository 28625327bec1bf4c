# The two set-up commands of the README: `make run` and `make test`.
# Both create the environment from nothing (Debian packages where apt is there,
# a virtual environment in .venv with flowlight and its dependencies), then run.
# pip does not byte-compile the packages (--no-compile): Python compiles what is imported
# on first import, about 20 CPU-s less than compiling all of them at install.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.flowlight-installed

.PHONY: run test setup clean lessons lessons-html docs

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/system-deps.sh
	bash scripts/system-deps.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@echo "make: installing flowlight and its Python dependencies into $(VENV) with pip (a few minutes the first time)"
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q --no-compile -e '.[test,lessons,docs]'
	@echo "make: $(VENV) is ready"
	touch $@

# The main job: every built-in scene on the default CPU backend, images in out/.
run: $(STAMP)
	$(VENV)/bin/flowlight demo --out out

# The suite starts many interpreters (the fork servers, the lessons' Jupyter kernels,
# the windows, the commands that need a fresh one): each compiles what it imports
# unless a compiled copy is cached. So the run caches them in build/pycache (absolute:
# the tests change folder), even where the environment says not to write any
# (PYTHONDONTWRITEBYTECODE, set in some CI images), and none is written beside a source.
test: $(STAMP)
	env -u PYTHONDONTWRITEBYTECODE PYTHONPYCACHEPREFIX="$(CURDIR)/build/pycache" $(PY) -m pytest -q

# The lessons in JupyterLab, from this environment. A double click opens lessons/*.py as
# notebooks (jupytext's "Jupytext Notebook" viewer, set in jupyterlab/settings/overrides.json,
# the project's own JupyterLab settings: nothing in the user's home); as root (a classroom
# container) with --allow-root; with no display (DISPLAY unset) without a browser, the
# address with its token printed instead. The lessons' figure files go to out/lessons/, as
# from a plain script run (not lessons/out/, beside the lessons; FLOWLIGHT_LESSON_OUT wins).
# No news feed or update check (no toast on the projector, nothing fetched). LAB_OPTIONS:
# more options (a port, a token).
LAB_OPTIONS ?=
LAB := $(VENV)/bin/jupyter lab --notebook-dir=lessons --LabApp.app_settings_dir="$(CURDIR)/jupyterlab/settings" \
	$(if $(filter 0,$(shell id -u)),--allow-root) $(if $(DISPLAY),,--no-browser)
lessons: $(STAMP)
	FLOWLIGHT_LESSON_OUT="$${FLOWLIGHT_LESSON_OUT:-$(CURDIR)/out/lessons}" $(LAB) $(LAB_OPTIONS)

# Executed HTML copies of the lessons for students who install nothing, one file each
# (images inline): build/lessons/NN_title.html, every lesson in lessons/. Generated, so
# not in git (build/ is ignored).
lessons-html: $(STAMP)
	$(PY) -m flowlight.apps.lessons --html build/lessons

# The documentation site: the README as its front page, docs/*.md, every lesson executed
# (each in a fresh kernel), built by Sphinx with MyST-NB (docs/site/conf.py) into
# build/site/ (open build/site/index.html); nothing fetched from the network.
# tests/test_docs_site.py builds it and opens every page in headless Chromium.
docs: $(STAMP)
	$(PY) scripts/docs_site.py --out build/site

clean:
	rm -rf $(VENV) out build dist .pytest_cache
