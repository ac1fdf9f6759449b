# The two entry points of a fresh machine (see README):
#   make reproduce   - install into .venv and run the default workflow
#   make test        - install into .venv and run the test suite
#   make docs        - build the manual (docs/manual) into docs/_build/html, warnings as errors
# Knobs: PYTHON (interpreter that creates .venv), CORES (snakemake -j), VENV (folder).
PYTHON ?= python3
VENV   ?= .venv
CORES  ?= 2

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[test]'
	touch $@

.PHONY: install test reproduce bench docs docs-figures docs-table
install: $(VENV)/.installed

test: install
	$(VENV)/bin/python -m pytest -q -n auto --maxprocesses 4 --dist loadgroup

# The run's wall seconds go to results/default/wall_seconds.txt when it ran jobs (the
# default-run study reads them: snakemake -j2 default_run).
reproduce: install
	@start=$$(date +%s); before=$$(ls results/default/benchmarks 2>/dev/null | wc -l); \
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VENV)/bin/snakemake -j$(CORES) || exit $$?; \
	after=$$(ls results/default/benchmarks 2>/dev/null | wc -l); \
	if [ "$$after" != "$$before" ]; then echo $$(( $$(date +%s) - start )) > results/default/wall_seconds.txt; fi

bench: install
	@echo "make bench: DEM throughput at particle_scale 2 and 1 (the paper's size), 1 and 2 threads."
	@echo "  The first run generates and caches a settled bed per scale in results/bench/ (~36,000 disks,"
	@echo "  1-2 min; ~146,000 disks, 10-13 min on two cores); every later run starts timing at once."
	$(VENV)/bin/leakdem bench --scale 2 1 --json docs/runs/bench.json
	@if command -v lmp >/dev/null 2>&1 || command -v lmp_serial >/dev/null 2>&1; then \
	  echo "bench: LAMMPS found: timing it on the same bed (../shared/lammps-same-bed/README.md)"; \
	  $(VENV)/bin/python benchmarks/lammps_same_bed.py --out docs/runs/lammps_same_bed.csv; \
	else echo "bench: no LAMMPS (lmp) on the PATH: docs/runs/lammps_same_bed.csv left as it is"; fi

# The manual (Sphinx, MyST Markdown, sources in docs/manual): docs/_build/html/index.html.
# The test suite builds it the same way (tests/docs), so CI (make test) fails on a warning.
DOCS_OUT ?= docs/_build/html
docs: install
	$(VENV)/bin/python -m sphinx -W --keep-going -q -b html -d docs/_build/doctrees docs/manual $(DOCS_OUT)
	@echo "docs: open $(DOCS_OUT)/index.html"

# The run outputs the manual shows (docs/runs/), copied from finished runs in results/ by the
# studies' registry (leakdem.studies: every study, its command and its run outputs); those
# whose run has not been made are listed with the command that makes them.
docs-figures: install
	$(VENV)/bin/leakdem study --collect
	$(VENV)/bin/python -m leakdem.report.headline README.md docs/manual/index.md && echo "README.md, docs/manual/index.md: generated blocks refreshed"

# The manual's configuration table (docs/manual/configuration.md builds it from the schema
# and config/config.yaml); printed after checking the schema against the package.
docs-table: install
	$(VENV)/bin/python -m leakdem.docs
