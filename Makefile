# The two entry points of a fresh machine (see README):
#   make reproduce   - install into .venv and run the default workflow
#   make test        - install into .venv and run the test suite
PYTHON ?= python3
VENV   ?= .venv
CORES  ?= 2

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[test]'
	touch $@

.PHONY: install test reproduce bench
install: $(VENV)/.installed

test: install
	$(VENV)/bin/python -m pytest -q

reproduce: install
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VENV)/bin/snakemake -j$(CORES)

bench: install
	$(VENV)/bin/leakdem bench --scale 2 1
