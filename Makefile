# The two commands of the README:  make run  (set up, then open the window on the sample walk)
#                                  make test (set up, install what the tests need, run them)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
AOT    := sims_core/_kernels_aot.json
KERNEL_SOURCES := sims_core/formats/walklog_scan.py sims_core/processing/steps.py \
	sims_core/processing/heading/state.py sims_core/processing/heading/compass.py \
	sims_core/processing/heading/filters.py sims_core/processing/heading/adaptive.py \
	sims_core/analysis/sweep.py sims_core/photos/composite.py

.PHONY: setup run test test-random mutation system-deps bench sample clean screenshots bundle bundle-check kernels

setup: $(STAMP) $(AOT)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --upgrade pip
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	@touch $(STAMP)

# the kernels compiled ahead of time (sims_core/_aot.py): the first long walk then runs at
# full speed with no compiling, and numba is never imported; built again when a kernel's
# source changes (until then that module's kernels fall back to the JIT)
$(AOT): $(STAMP) sims_core/_aot.py sims_core/_aot_build.py $(KERNEL_SOURCES)
	@$(BIN)/python -m sims_core._aot_build || echo "make: the kernels were not compiled \
	ahead of time (is a C compiler installed?); SIMS runs them with numba's JIT instead" >&2

system-deps:
	@sh scripts/system-deps.sh

kernels: $(STAMP)
	$(BIN)/python -m sims_core._aot_build

SAMPLE := resources/sample_walk

run: setup
	$(BIN)/sims demo

# real screenshots of the window (offscreen) for the README: resources/screenshots/*.png
screenshots: setup
	$(BIN)/python scripts/screenshots.py

# the suite on both cores (pytest-xdist), in file order; make test-random runs it once in a
# random order (pytest-randomly; the seed it prints reruns that order: add --randomly-seed=N
# to the pytest line), to show that no test leans on another having run first
test: setup system-deps
	SIMS_STRICT_SKIPS=1 $(BIN)/python -m pytest -p no:randomly -n 2

test-random: setup system-deps
	SIMS_STRICT_SKIPS=1 $(BIN)/python -m pytest -n 2

# mutation testing of the core's critical modules ([tool.mutmut] in pyproject.toml), with
# the kernels in plain Python so that each mutant runs; not part of make test (hours for
# all of them: MODULES=sims_core.photos.matching runs one). Scores: docs/testing.md
MODULES ?=
mutation: setup
	$(BIN)/python -m pip install --quiet --disable-pip-version-check 'mutmut>=3.3,<4'
	rm -rf mutants
	SIMS_NO_JIT=1 $(BIN)/mutmut run --max-children 2 $(if $(MODULES),"$(MODULES)*")
	$(BIN)/mutmut results

bench: setup
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test,bench]'
	$(BIN)/python benchmarks/decode.py
	$(BIN)/python benchmarks/heading.py
	$(BIN)/python benchmarks/pipeline.py
	$(BIN)/python benchmarks/sweep.py
	$(BIN)/python benchmarks/correction.py
	$(BIN)/python benchmarks/startup.py
	$(BIN)/python benchmarks/window.py
	$(BIN)/python benchmarks/live.py
	$(BIN)/python benchmarks/live.py --window --walk
	$(BIN)/python benchmarks/heading_peers.py ../shared/real/ipol_*

accuracy: setup
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test,bench]'
	$(BIN)/python scripts/accuracy.py --walks 20 --laps 10 $(if $(GAIT_TRIALS),--gait-trials "$(GAIT_TRIALS)")

# regenerate the bundled sample walk (deterministic: the same bytes every time)
sample: setup
	rm -rf resources/sample_walk
	$(BIN)/sims simulate resources/sample_walk --seed 1 --laps 10

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis sims_core/_kernels_aot*

# the PyInstaller one-folder bundle (installer/): dist/sims/, built in its own environment
# (pip install . compiles the kernels into the wheel: setup.py), and the download made of it,
# dist/sims-VERSION-linux-ARCH.tar.zst: the folder, the desktop files and install.sh
BUNDLE_VENV := build/bundle-venv
VERSION := $(shell sed -n 's/^version = "\(.*\)"/\1/p' pyproject.toml)
ARCHIVE := sims-$(VERSION)-$(shell uname -s | tr A-Z a-z)-$(shell uname -m)

bundle:
	@test -x $(BUNDLE_VENV)/bin/python || $(PYTHON) -m venv $(BUNDLE_VENV)
	rm -rf build/lib build/bdist.*   # setuptools packs whatever an earlier build left there
	$(BUNDLE_VENV)/bin/python -m pip install --quiet --disable-pip-version-check . pyinstaller
	$(BUNDLE_VENV)/bin/pyinstaller --noconfirm --log-level WARN --distpath dist \
	    --workpath build/pyinstaller installer/sims.spec
	@command -v zstd >/dev/null || { echo "make bundle: zstd is needed for the archive \
	(apt-get install zstd)" >&2; exit 1; }
	rm -rf build/archive dist/$(ARCHIVE).tar.zst
	mkdir -p build/archive/$(ARCHIVE)/share
	cp -a dist/sims build/archive/$(ARCHIVE)/sims
	cp installer/linux/install.sh build/archive/$(ARCHIVE)/
	cp installer/linux/org.sims.Sims.* build/archive/$(ARCHIVE)/share/
	tar -C build/archive -I 'zstd -19 -T0 -q' -cf dist/$(ARCHIVE).tar.zst $(ARCHIVE)
	@echo "make bundle: dist/sims/ and dist/$(ARCHIVE).tar.zst"

# not part of `make test` (minutes): a clean environment, the bundle, and the bundle run
bundle-check:
	rm -rf $(BUNDLE_VENV) build/pyinstaller dist/sims
	$(MAKE) bundle
	$(PYTHON) installer/bundle_check.py dist/sims dist/$(ARCHIVE).tar.zst
