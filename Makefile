# Everything a new machine needs is set up from here: the first `make test` builds the venvs.
PYTHON ?= python3.11
VENV_DIR := .venv
# Blender versions the tests run on: 4.2 LTS (the oldest the manifest allows), 4.5 LTS and 5.0.
# BPY runs the demo, the CLI and the benchmarks.
BLENDER_VERSIONS := 4.2 4.5 5.0
BPY := 4.5
PY := $(VENV_DIR)/bpy-$(BPY)/bin/python
DEMO_ARGS ?=
BENCH_ARGS ?=

.PHONY: venv test test-core test-blender extension demo bench profile accuracy clean
venv: $(foreach v,$(BLENDER_VERSIONS),$(VENV_DIR)/bpy-$(v)/.installed)

$(VENV_DIR)/bpy-%/.installed: requirements-bpy-%.txt
	$(PYTHON) -m venv $(VENV_DIR)/bpy-$*
	$(VENV_DIR)/bpy-$*/bin/pip install --quiet --disable-pip-version-check -r $<
	touch $@

# Pure math first (fast, no Blender), then the Blender tests on every supported version.
test: venv
	$(PY) -m pytest -q tests/core
	@set -e; for v in $(BLENDER_VERSIONS); do \
		echo "== Blender $$v"; \
		$(VENV_DIR)/bpy-$$v/bin/python -m pytest -q tests/blender tests/assets; \
	done

test-core: $(VENV_DIR)/bpy-$(BPY)/.installed
	$(PY) -m pytest -q tests/core

test-blender: $(VENV_DIR)/bpy-$(BPY)/.installed
	$(PY) -m pytest -q tests/blender

extension: $(VENV_DIR)/bpy-$(BPY)/.installed
	$(PY) scripts/build_extension.py --output-dir dist

demo: $(VENV_DIR)/bpy-$(BPY)/.installed
	$(PY) scripts/demo.py $(DEMO_ARGS)

# Not part of `make test`: about 3 minutes on 2 cores; writes bench/results.json.
bench: $(VENV_DIR)/bpy-$(BPY)/.installed
	$(PY) scripts/bench.py $(BENCH_ARGS)

# Not part of `make test`: line-by-line timings of the handler on the benchmark's scene, about
# 15 s; writes bench/handler_profile.txt. Installs line_profiler into the venv first.
profile: $(VENV_DIR)/bpy-$(BPY)/.installed
	$(VENV_DIR)/bpy-$(BPY)/bin/pip install --quiet --disable-pip-version-check -r requirements-profile.txt
	$(PY) scripts/profile_handler.py

# Not part of `make test`: about 20 s; writes bench/accuracy.json and docs/accuracy_heatmap.png.
accuracy: $(VENV_DIR)/bpy-$(BPY)/.installed
	$(PY) scripts/accuracy.py

clean:
	rm -rf $(VENV_DIR) dist
