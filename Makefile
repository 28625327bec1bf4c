# The two set-up commands of the README: `make run` and `make test`.
# Both create the environment from nothing (Debian packages where apt is there,
# a virtual environment in .venv with flowlight and its dependencies), then run.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.flowlight-installed

.PHONY: run test setup clean lessons lessons-html

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/system-deps.sh
	bash scripts/system-deps.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@echo "make: installing flowlight and its Python dependencies into $(VENV) with pip (a few minutes the first time)"
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,lessons]'
	@echo "make: $(VENV) is ready"
	touch $@

# The main job: every built-in scene on the default CPU backend, images in out/.
run: $(STAMP)
	$(VENV)/bin/flowlight demo --out out

test: $(STAMP)
	$(PY) -m pytest -q

# The lessons in JupyterLab, from this environment (jupytext opens lessons/*.py as notebooks).
lessons: $(STAMP)
	$(VENV)/bin/jupyter lab --notebook-dir=lessons

# Executed HTML copies of the lessons for students who install nothing: docs/lessons/*.html
lessons-html: $(STAMP)
	$(PY) -m flowlight.apps.lessons --html docs/lessons

clean:
	rm -rf $(VENV) out build dist .pytest_cache
