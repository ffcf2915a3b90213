# Everything a new machine needs is set up from here: `make test` builds the venvs on first use.
PYTHON ?= python3.11
VENV_DIR := .venv
BLENDER_VERSIONS := 4.5 5.0
# The default Blender for demo, extension and CLI runs.
BPY := 4.5
PY := $(VENV_DIR)/bpy-$(BPY)/bin/python

.PHONY: venv test test-core test-blender extension demo clean
venv: $(foreach v,$(BLENDER_VERSIONS),$(VENV_DIR)/bpy-$(v)/.installed)

$(VENV_DIR)/bpy-%/.installed: requirements-bpy-%.txt
	$(PYTHON) -m venv $(VENV_DIR)/bpy-$*
	$(VENV_DIR)/bpy-$*/bin/pip install --quiet --disable-pip-version-check -r $<
	touch $@

# Pure math first (fast, no Blender), then the Blender tests on every supported version.
test: venv
	$(PY) -m pytest -q tests/core
	$(foreach v,$(BLENDER_VERSIONS),$(VENV_DIR)/bpy-$(v)/bin/python -m pytest -q tests/blender || exit 1;)

test-core: $(VENV_DIR)/bpy-$(BPY)/.installed
	$(PY) -m pytest -q tests/core

test-blender: $(VENV_DIR)/bpy-$(BPY)/.installed
	$(PY) -m pytest -q tests/blender

clean:
	rm -rf $(VENV_DIR) dist
