# Everything a new machine needs is set up from here: the first `make test` builds the venvs.
VENV_DIR := .venv
# Blender versions the tests run on: every LTS from the manifest's minimum (4.2, 4.5, 5.2) and the
# newest release (5.3). BPY runs the demo, the CLI and the benchmarks: the newest LTS.
BLENDER_VERSIONS := 4.2 4.5 5.2 5.3
BPY := 5.2
# The Python each bpy wheel is built for: 4.2-5.0 are Python 3.11 wheels, 5.1 and later 3.13.
python_of = $(if $(filter 4.% 5.0,$(1)),3.11,3.13)
# That Python: PYTHON3_11 / PYTHON3_13 if given, else pythonX.Y on PATH, else pyenv's; or one line
# saying how to get it.
PYTHON3_11 ?=
PYTHON3_13 ?=
find_python = $(or $(PYTHON$(subst .,_,$(1))),$(shell \
	if python$(1) -c '' 2>/dev/null; then command -v python$(1); \
	elif p=$$(pyenv prefix $(1) 2>/dev/null) && "$$p/bin/python$(1)" -c '' 2>/dev/null; then echo "$$p/bin/python$(1)"; fi))
PY := $(VENV_DIR)/bpy-$(BPY)/bin/python
CHROMIUM ?= /usr/bin/chromium
export CHROMIUM
DEMO_ARGS ?=
BENCH_ARGS ?=

# A quick way in: only what the command line and the demo need, the newest LTS's venv.
setup: $(VENV_DIR)/bpy-$(BPY)/.ready
	@echo "ready: $(PY) scripts/kimono_cli.py --help, or make demo"

.PHONY: setup venv test test-core test-blender lint extension demo bench profile accuracy clean web
venv: $(foreach v,$(BLENDER_VERSIONS),$(VENV_DIR)/bpy-$(v)/.ready) $(VENV_DIR)/lint/.installed $(VENV_DIR)/farm/.installed \
	web/node_modules/.installed $(CHROMIUM)

$(VENV_DIR)/bpy-%/.installed: requirements-bpy-%.txt
	@py="$(call find_python,$(call python_of,$*))"; [ -n "$$py" ] || { echo "bpy $* needs Python $(call python_of,$*): install it (e.g. 'pyenv install $(call python_of,$*)') or pass PYTHON$(subst .,_,$(call python_of,$*))=/path/to/python$(call python_of,$*)"; exit 1; }; \
	"$$py" -m venv $(VENV_DIR)/bpy-$*
	$(VENV_DIR)/bpy-$*/bin/pip install --quiet --disable-pip-version-check -r $<
	touch $@

# The checkout's packages (kimono_addon, kimono_lab) importable in the venv, as an editable
# install would make them: a .pth file naming this folder.
$(VENV_DIR)/bpy-%/.ready: $(VENV_DIR)/bpy-%/.installed
	$(VENV_DIR)/bpy-$*/bin/python -c "import site, sys; open(site.getsitepackages()[0] + '/kimono-checkout.pth', 'w').write(sys.argv[1] + '\n')" "$(CURDIR)"
	touch $@

# The linter, pinned, in a venv of its own (any Python it supports).
$(VENV_DIR)/lint/.installed: requirements-lint.txt
	"$(or $(call find_python,3.13),$(call find_python,3.11))" -m venv $(VENV_DIR)/lint
	$(VENV_DIR)/lint/bin/pip install --quiet --disable-pip-version-check -r $<
	touch $@

# Open Job Description's CLI, pinned, for the farm template's tests (openjd check, openjd run).
$(VENV_DIR)/farm/.installed: requirements-farm.txt
	"$(or $(call find_python,3.11),$(call find_python,3.13))" -m venv $(VENV_DIR)/farm
	$(VENV_DIR)/farm/bin/pip install --quiet --disable-pip-version-check -r $<
	touch $@

# The web viewer's packages (three.js; playwright-core for its browser test), pinned by the lock
# file, and Debian's Chromium for that test.
web/node_modules/.installed: web/package-lock.json
	cd web && npm ci --no-audit --no-fund --loglevel=error
	touch $@
$(CHROMIUM):
	@command -v apt-get >/dev/null || { echo "the web viewer's test needs Chromium: pass CHROMIUM=/path/to/chromium"; exit 1; }
	DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null 2>&1 || \
		{ apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null; }

lint: $(VENV_DIR)/lint/.installed
	$(VENV_DIR)/lint/bin/ruff check kimono_addon kimono_lab scripts tests

# The linter; pure math and the lab's own pure tests (fast, no Blender) on numpy 1.26 (4.2's
# venv) and numpy 2 (the newest LTS's, deprecations as errors); then the Blender tests on every
# supported version.
CORE_NUMPY1 := 4.2
test: venv
	$(VENV_DIR)/lint/bin/ruff check kimono_addon kimono_lab scripts tests
	$(VENV_DIR)/bpy-$(CORE_NUMPY1)/bin/python -m pytest -q tests/core tests/lab
	$(PY) -m pytest -q -W error::DeprecationWarning -W error::PendingDeprecationWarning tests/core tests/lab
	node --test tests/farm/ tests/web/
	@set -e; for v in $(BLENDER_VERSIONS); do \
		echo "== Blender $$v"; \
		if [ "$$v" = "$(BPY)" ]; then only=""; else only="not whole_pipeline"; fi; \
		$(VENV_DIR)/bpy-$$v/bin/python -m pytest -q tests/blender tests/assets -m "$$only"; \
	done

test-core: $(VENV_DIR)/bpy-$(BPY)/.ready
	$(PY) -m pytest -q tests/core tests/lab

test-blender: $(VENV_DIR)/bpy-$(BPY)/.ready
	$(PY) -m pytest -q tests/blender

extension: $(VENV_DIR)/bpy-$(BPY)/.ready
	$(PY) scripts/build_extension.py --output-dir dist

demo: $(VENV_DIR)/bpy-$(BPY)/.ready
	$(PY) scripts/demo.py $(DEMO_ARGS)

# Not part of `make test`: about 3 minutes on 2 cores; writes bench/results.json.
bench: $(VENV_DIR)/bpy-$(BPY)/.ready
	$(PY) scripts/bench.py $(BENCH_ARGS)

# Not part of `make test`: line-by-line timings of the handler on the benchmark's scene, about
# 15 s; writes bench/handler_profile.txt. Installs line_profiler into the venv first.
profile: $(VENV_DIR)/bpy-$(BPY)/.ready
	$(VENV_DIR)/bpy-$(BPY)/bin/pip install --quiet --disable-pip-version-check -r requirements-profile.txt
	$(PY) scripts/profile_handler.py

# Not part of `make test`: about 20 s; writes bench/accuracy.json and docs/accuracy_heatmap.png.
accuracy: $(VENV_DIR)/bpy-$(BPY)/.ready
	$(PY) scripts/accuracy.py

clean:
	rm -rf $(VENV_DIR) dist

# The web viewer on the sample kimono driven by CMU 01_01, set up as the demo sets it up (the
# sample's defaults, Automatic Regions): exported to web/kimono.glb (not kept in the repository),
# then served at http://127.0.0.1:8000/ by web/serve.mjs (web/ only, this machine only) until Ctrl-C.
web: $(VENV_DIR)/bpy-$(BPY)/.ready web/node_modules/.installed
	mkdir -p out/web
	$(PY) scripts/kimono_cli.py build --garment Kimono --manifest assets/kimono/manifest.json \
		--armature assets/kimono/base.blend --auto-regions --out out/web/kimono.blend --overwrite
	$(PY) scripts/kimono_cli.py export-gltf out/web/kimono.blend --bvh assets/mocap/cmu_01_01.bvh \
		--out web/kimono.glb --overwrite
	node web/serve.mjs --port 8000
