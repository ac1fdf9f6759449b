# The two entry points of a fresh machine (see README):
#   make reproduce   - install into .venv and run the default workflow
#   make test        - install into .venv and run the test suite
# Knobs: PYTHON (interpreter that creates .venv), CORES (snakemake -j), VENV (folder).
PYTHON ?= python3
VENV   ?= .venv
CORES  ?= 2

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[test]'
	touch $@

.PHONY: install test reproduce bench docs-figures docs-table
install: $(VENV)/.installed

test: install
	$(VENV)/bin/python -m pytest -q -n auto --maxprocesses 4 --dist loadgroup

reproduce: install
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VENV)/bin/snakemake -j$(CORES)

bench: install
	@echo "make bench: DEM throughput at particle_scale 2 and 1 (the paper's size), 1 and 2 threads."
	@echo "  The first run generates and caches a settled bed per scale in results/bench/ (~36,000 disks,"
	@echo "  1-2 min; ~146,000 disks, 10-13 min on two cores); every later run starts timing at once."
	$(VENV)/bin/leakdem bench --scale 2 1

# The README's images, copied from a finished default run (make reproduce; the
# convergence plot from snakemake -j2 convergence).
DOCS_FIGURES = results/default/figures/fig06_flow_field.png:docs/fig06_default.png \
               results/default/figures/fig07_displacement_maps.png:docs/fig07_default.png \
               results/default/claims_vs_horizon.png:docs/claims_vs_horizon_default.png \
               results/default/claims.md:docs/claims_default.md \
               results/default/convergence/convergence.png:docs/convergence_default.png
docs-figures:
	@for pair in $(DOCS_FIGURES); do \
	  src=$${pair%%:*}; dst=$${pair#*:}; \
	  if [ ! -f "$$src" ]; then echo "docs-figures: $$src is missing: run 'make reproduce' (and 'snakemake -j2 convergence') first" >&2; exit 2; fi; \
	done
	@for pair in $(DOCS_FIGURES); do \
	  src=$${pair%%:*}; dst=$${pair#*:}; cp "$$src" "$$dst"; echo "$$src -> $$dst"; \
	done

# The README's configuration table, from the schema and config/config.yaml.
docs-table: install
	$(VENV)/bin/python -m leakdem.docs
