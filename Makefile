# bsolid: `make demo` and `make test` set everything up themselves.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(abspath $(VENV))/bin:$(PATH)
RUST_SRC := $(shell find crates -name '*.rs' -o -name 'Cargo.toml') Cargo.toml $(wildcard Cargo.lock)

.PHONY: all demo test test-rust test-python bench lint clean

all: test

$(VENV)/.venv-ok:
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "maturin>=1.7,<2"
	touch $@

# Build the Rust extension and install the package (editable) with its test extras.
$(VENV)/.built: $(VENV)/.venv-ok $(RUST_SRC) pyproject.toml
	$(VENV)/bin/maturin develop --release --extras test,bench -q
	touch $@

demo: $(VENV)/.built
	$(PY) -m bsolid.paper
	$(VENV)/bin/bsolid paper --out out/paper
	@echo "open out/paper/index.html for the gallery"

test: test-rust test-python

# The core twice: built for this CPU (as the extension is: AVX2, FMA), and
# for baseline x86-64, where the kernels take their non-FMA branches.
test-rust:
	cargo test -p bsolid-core --quiet
ifeq ($(shell uname -m),x86_64)
	RUSTFLAGS="-C target-cpu=x86-64" cargo test -p bsolid-core --quiet --target-dir target/portable
endif

test-python: $(VENV)/.built
	$(PY) -m pytest -q

# The peers side by side (writes BENCHMARKS.md), then the core's criterion benches.
bench: $(VENV)/.built
	$(PY) benchmarks/run.py
	cargo bench -p bsolid-core --bench evaluate

lint: $(VENV)/.built
	cargo clippy --workspace --all-targets -- -D warnings
	cargo fmt --all --check

clean:
	rm -rf $(VENV) target python/bsolid/*.so
