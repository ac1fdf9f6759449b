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

reproduce: install
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VENV)/bin/snakemake -j$(CORES)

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

# The run outputs the manual shows (docs/runs/), copied from finished runs in results/:
# the default run (make reproduce), its speed/accuracy study (snakemake -j2 convergence),
# the particle-size ladder (snakemake -j2 ladder), the shoulder-height study
# (python benchmarks/shoulder_height.py), the seepage inlet study (python benchmarks/inlet_study.py), the verification gallery (leakdem verify) and the
# example profiles' figures V1-V4.
# Each pair is copied when its run has made it; the others are listed with the command
# that makes them, and the manual says they are missing until they are there.
DOCS_FIGURES = results/default/figures/fig06_flow_field.png:docs/runs/fig06_default.png:make+reproduce \
               results/default/figures/fig07_displacement_maps.png:docs/runs/fig07_default.png:make+reproduce \
               results/default/claims_vs_horizon.png:docs/runs/claims_vs_horizon_default.png:make+reproduce \
               results/default/claims.md:docs/runs/claims_default.md:make+reproduce \
               results/default/peak_location.md:docs/runs/peak_location.md:make+reproduce \
               results/default/convergence/convergence.md:docs/runs/convergence_default.md:snakemake+-j2+convergence \
               results/default/convergence/convergence.png:docs/runs/convergence_default.png:snakemake+-j2+convergence \
               results/default/ladder/ladder.md:docs/runs/ladder.md:snakemake+-j2+ladder \
               results/default/ladder/ladder.png:docs/runs/ladder.png:snakemake+-j2+ladder \
               results/default/ladder/ladder_claims.md:docs/runs/ladder_claims.md:snakemake+-j2+ladder \
               results/default/ladder/ladder.csv:docs/runs/ladder.csv:snakemake+-j2+ladder \
               results/default/ladder/discretisation.csv:docs/runs/discretisation.csv:snakemake+-j2+ladder \
               results/default/ladder/change/change_ladder.md:docs/runs/change_ladder.md:snakemake+-j2+change_ladder \
               results/default/ladder/change/change_discretisation.csv:docs/runs/change_discretisation.csv:snakemake+-j2+change_ladder \
               results/default/ladder/anchor/anchor.csv:docs/runs/anchor.csv:snakemake+-j2+anchor \
               results/default/ladder/anchor/anchor.md:docs/runs/anchor.md:snakemake+-j2+anchor \
               results/default/ladder/anchor/anchor.png:docs/runs/anchor.png:snakemake+-j2+anchor \
               results/default/shoulder_height.md:docs/runs/shoulder_height.md:python+benchmarks/shoulder_height.py \
               results/default/inlet/inlet_study.md:docs/runs/inlet_study.md:python+benchmarks/inlet_study.py \
               results/default/inflow_mesh.md:docs/runs/inflow_mesh.md:python+benchmarks/inflow_mesh.py \
               results/verify/verify.md:docs/runs/verify.md:leakdem+verify \
               results/model_reading.md:docs/runs/model_reading.md:leakdem+model-reading \
               results/model_reading.csv:docs/runs/model_reading.csv:leakdem+model-reading \
               results/default/pfc_circles.md:docs/runs/pfc_circles.md:leakdem+pfc-circles+--folder+results/default \
               results/crown_head/pfc_circles.md:docs/runs/pfc_circles_crown.md:leakdem+pfc-circles+--folder+results/crown_head \
               results/disjoint_seeds/claims.md:docs/runs/claims_disjoint_seeds.md:leakdem+claims+on+results/disjoint_seeds \
               results/claims_seeds.md:docs/runs/claims_seeds.md:leakdem+claims-compare \
               results/shoulder_defect/figures/figV1_settlement_by_defect.png:docs/runs/figV1_shoulder_defect.png:snakemake+-j2+--configfile+config/examples/shoulder_defect.yaml \
               results/shoulder_defect/figures/figV2_erosion_by_defect.png:docs/runs/figV2_shoulder_defect.png:snakemake+-j2+--configfile+config/examples/shoulder_defect.yaml \
               results/two_layer/figures/figV3_layers_map.png:docs/runs/figV3_two_layer.png:snakemake+-j2+--configfile+config/examples/two_layer.yaml \
               results/two_layer/figures/figV4_eroded_by_layer.png:docs/runs/figV4_two_layer.png:snakemake+-j2+--configfile+config/examples/two_layer.yaml
docs-figures:
	@copied=0; for entry in $(DOCS_FIGURES); do \
	  src=$${entry%%:*}; rest=$${entry#*:}; dst=$${rest%%:*}; cmd=$$(echo "$${rest#*:}" | tr '+' ' '); \
	  if [ -f "$$src" ]; then cp "$$src" "$$dst"; echo "$$src -> $$dst"; copied=$$((copied + 1)); \
	  else echo "docs-figures: $$src is missing (run '$$cmd'); $$dst left as it is" >&2; fi; \
	done; \
	if [ $$copied -eq 0 ]; then echo "docs-figures: nothing to copy: run 'make reproduce' first" >&2; exit 2; fi; \
	$(VENV)/bin/python -m leakdem.report.headline README.md docs/manual/index.md && echo "README.md, docs/manual/index.md: generated blocks refreshed"

# The manual's configuration table (docs/manual/configuration.md builds it from the schema
# and config/config.yaml); printed after checking the schema against the package.
docs-table: install
	$(VENV)/bin/python -m leakdem.docs
