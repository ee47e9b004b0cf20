# bsolid: `make demo` and `make test` set everything up themselves.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(abspath $(VENV))/bin:$(PATH)
RUST_SRC := $(shell find crates -path crates/bsolid-core/fuzz -prune -o \( -name '*.rs' -o -name 'Cargo.toml' \) -print) Cargo.toml $(wildcard Cargo.lock)

.PHONY: all demo test test-rust test-python test-js test-fuzz fuzz fuzz-tool bench lint wheel clean docs viewer chromium

all: test

$(VENV)/.venv-ok:
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "maturin>=1.7,<2"
	touch $@

# The browser front-end (viewer/: three.js and OrbitControls, bundled by
# esbuild into one ES module that ships in the package). npm ci installs the
# exact versions of viewer/package-lock.json once; the bundle is a build
# output, rebuilt when a source changes, never edited by hand.
VIEWER_BUNDLE := python/bsolid/viewer/static/bsolid-viewer.js
VIEWER_SRC := $(wildcard viewer/src/*.js) viewer/package.json viewer/package-lock.json

viewer/node_modules/.ok: viewer/package.json viewer/package-lock.json
	cd viewer && npm ci --no-audit --no-fund --loglevel=error
	touch $@

$(VIEWER_BUNDLE): viewer/node_modules/.ok $(VIEWER_SRC)
	cd viewer && npm run --silent build
	@test -s $@

viewer: $(VIEWER_BUNDLE)

# The JavaScript unit tests (node's test runner): the binary decoding, the
# cut caps, the camera.
test-js: viewer/node_modules/.ok
	cd viewer && npm test --silent

# The browser tests drive Debian's Chromium (Playwright cannot download a
# browser here): installed with apt-get when missing.
CHROMIUM ?= /usr/bin/chromium
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
chromium:
	@test -x $(CHROMIUM) || { $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq chromium; }

# Build the Rust extension and install the package (editable) with its test extras.
# (the editable install reads the bundle from the tree: built first, it never
# makes the extension rebuild)
$(VENV)/.built: $(VENV)/.venv-ok $(RUST_SRC) pyproject.toml | $(VIEWER_BUNDLE)
	$(VENV)/bin/maturin develop --release --extras test,bench -q
	touch $@

demo: $(VENV)/.built $(VIEWER_BUNDLE)
	$(PY) -m bsolid.paper
	$(VENV)/bin/bsolid paper --out out/paper
	@echo "open out/paper/index.html for the gallery"

test: test-rust test-js test-python test-fuzz docs

# The documentation site (build/docs/html/index.html): Sphinx, with numpydoc
# for the API reference, MyST for the chapters docs/*.md and sphinx-gallery
# for examples/gallery, whose examples all run on every build (a failing one
# fails it); warnings are errors. The docs extra of pyproject.toml goes into
# the venv once (its own stamp), without rebuilding the extension.
DOCS_OUT := build/docs

$(VENV)/.docs: $(VENV)/.venv-ok pyproject.toml
	$(PY) -c 'import tomllib; print("\n".join(tomllib.load(open("pyproject.toml", "rb"))["project"]["optional-dependencies"]["docs"]))' > $(VENV)/docs-requirements.txt
	$(PY) -m pip install -q -r $(VENV)/docs-requirements.txt
	touch $@

docs: $(VENV)/.built $(VENV)/.docs $(VIEWER_BUNDLE)
	$(VENV)/bin/sphinx-build -W --keep-going -E -q -b html docs $(DOCS_OUT)/html
	@echo "open $(DOCS_OUT)/html/index.html"

# The core's tests on the kernels this CPU gets (AVX-512 or AVX2+FMA where it
# has them), then the same build again with BSOLID_SIMD=baseline: the kernels'
# baseline copies (no FMA), as on a CPU without AVX2 (docs/architecture.md,
# "Build flags").
test-rust:
	cargo test -p bsolid-core --quiet
	BSOLID_SIMD=baseline cargo test -p bsolid-core --quiet

test-python: $(VENV)/.built $(VIEWER_BUNDLE) chromium
	$(PY) -m pytest -q

# cargo fuzz (nightly, libFuzzer) on the core: arbitrary input to the
# constructor and evaluation, chains of refinements, and the voxel occupancy
# test (crates/bsolid-core/fuzz).
# `make fuzz` runs each target FUZZ_TIME seconds, `make test` FUZZ_TEST_TIME.
# The seed corpora in the repository are only read: what a run finds goes to
# target/fuzz/corpus (cargo fuzz cmin it into the seeds when it adds coverage),
# a crashing input to crates/bsolid-core/fuzz/artifacts.
FUZZ_DIR := crates/bsolid-core/fuzz
FUZZ_TARGETS := construct_evaluate refine voxelize
FUZZ_TIME ?= 30
FUZZ_TEST_TIME ?= 20
FUZZ_RUN = cargo +nightly fuzz run --fuzz-dir $(FUZZ_DIR) --target-dir target/fuzz/build

fuzz-tool:
	@cargo fuzz --version >/dev/null 2>&1 || cargo install cargo-fuzz --locked

fuzz test-fuzz: fuzz-tool
	cargo +nightly fuzz build --fuzz-dir $(FUZZ_DIR) --target-dir target/fuzz/build
	@for t in $(FUZZ_TARGETS); do \
	  mkdir -p target/fuzz/corpus/$$t; \
	  if $(FUZZ_RUN) $$t target/fuzz/corpus/$$t $(FUZZ_DIR)/corpus/$$t -- \
	      -max_total_time=$(if $(filter fuzz,$@),$(FUZZ_TIME),$(FUZZ_TEST_TIME)) \
	      -rss_limit_mb=2048 -timeout=25 > target/fuzz/$$t.log 2>&1; then \
	    echo "fuzz $$t: $$(grep -E '^Done [0-9]+ runs' target/fuzz/$$t.log), no failure"; \
	  else \
	    tail -n 80 target/fuzz/$$t.log; echo "fuzz $$t failed (log: target/fuzz/$$t.log)"; exit 1; \
	  fi; \
	done

# The peers side by side (writes BENCHMARKS.md), then the core's criterion benches.
bench: $(VENV)/.built
	$(PY) benchmarks/run.py
	$(PY) benchmarks/iga.py
	cargo bench -p bsolid-core --bench evaluate

# An abi3 wheel (every CPython >= 3.11 on this platform) into dist/: baseline
# x86-64 code with the kernels' AVX2+FMA and AVX-512 copies chosen at run
# time, so it runs on any x86-64 CPU. Then its machine code is checked and it is installed in a
# fresh venv, with no Rust on PATH, for a smoke test (scripts/wheel_check.sh).
wheel: $(VENV)/.venv-ok $(VIEWER_BUNDLE)
	rm -f dist/bsolid-*.whl
	$(VENV)/bin/maturin build --release --out dist
	scripts/wheel_check.sh dist/bsolid-*.whl

lint: $(VENV)/.built
	cargo clippy --workspace --all-targets -- -D warnings
	cargo fmt --all --check

clean:
	rm -rf $(VENV) target python/bsolid/*.so viewer/node_modules $(VIEWER_BUNDLE)
	rm -rf $(DOCS_OUT) docs/gallery
