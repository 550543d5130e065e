# kirchhoff — common tasks. `make zones` runs the main job, `make test` the gates and tests.
CARGO   ?= cargo
PYTHON  ?= python3
VENV    := .venv
VPY     := $(VENV)/bin/python
TARGET  := $(or $(CARGO_TARGET_DIR),target)
BIN     := $(TARGET)/release/kirchhoff
SPEC    ?= sweeps/zones.toml
OUT     ?= results
# Python packages used to check that the tables open untouched in dataframe tools, and
# to build (maturin) and test (pytest, numpy; mypy for stubtest) the Python module.
PYDEPS  := pyarrow==26.0.1 polars==2.2.0 duckdb==2.0.1 pandas==3.1.1 numpy==2.4.6 maturin==1.16.0 pytest==9.2.0 mypy==2.4.1
# Pinned peers of `make compare` (bench/peers/), installed into the venv when missing.
PEERDEPS := numpy==2.4.6 scipy==1.17.1 jax==0.10.2 jaxlib==0.10.2 diffrax==0.7.2

ATLAS   ?= sweeps/atlas.toml

.PHONY: all build bin zones atlas atlas-check test lint fmt doc bench compare pycheck python pytest clean

all: build

build:
	$(CARGO) build --release --workspace

## Only the `kirchhoff` binary and what it links (not the Python module, the peers'
## driver or the test crate). `--workspace` keeps the features of every shared dependency
## those of `make build` / `make test`, so the two share their compiled dependencies
## (`-p kirchhoff-cli` alone would leave out the Python module's features, e.g. arrow's
## `ffi`, and `make test` would compile the Arrow/Parquet stack a second time).
bin:
	$(CARGO) build --release --workspace --bin kirchhoff

## The main job: the paper's eleven-zone stability diagram from the default spec.
zones: bin
	$(BIN) zones $(SPEC) --out $(OUT)

## The stability atlas over shape and density (sweeps/atlas.toml) into results/atlas.
atlas: bin
	$(BIN) atlas $(ATLAS)

## Issue 12's acceptance on the full run (after make atlas): every zone-finder boundary of
## every family station lies on a traced curve to 1e-9 in r.
atlas-check: $(VENV)/.stamp
	$(VPY) tests/atlas_stations.py results/atlas

## Gates and every test (what CI runs).
test:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --release -- -D warnings
	$(CARGO) clippy -p kirchhoff-sweep --no-default-features --features arrow --release -- -D warnings
	$(CARGO) test --release --workspace
	$(MAKE) pycheck
	$(MAKE) pytest
	$(MAKE) browser-check

## rustfmt check, clippy with -D warnings, rustdoc with -D warnings.
lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --release -- -D warnings
	$(CARGO) clippy -p kirchhoff-sweep --no-default-features --features arrow --release -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps

fmt:
	$(CARGO) fmt --all

doc:
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps

# (re-run when the Makefile changes: the pins live here)
$(VENV)/.stamp: Makefile
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --quiet --disable-pip-version-check $(PYDEPS)
	touch $@

## Opens freshly written tables with pyarrow, polars and DuckDB and checks columns,
## types and row counts (tests/dataframes.py).
pycheck: build $(VENV)/.stamp
	$(VPY) tests/dataframes.py --bin $(BIN)

## Builds the Python module (crates/python, with maturin) and installs it into .venv.
python: $(VENV)/.stamp
	rm -f $(TARGET)/wheels/kirchhoff-*.whl
	$(VENV)/bin/maturin build --release --quiet --manifest-path crates/python/Cargo.toml \
		--interpreter $(VPY) --out $(TARGET)/wheels
	$(VPY) -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps \
		$(TARGET)/wheels/kirchhoff-*-abi3-*.whl

## The Python module's tests (crates/python/tests) against the freshly built module and
## the command line.
pytest: build python
	KIRCHHOFF_BIN=$(abspath $(BIN)) $(VPY) -m pytest -q crates/python/tests

## The Python module's benchmarks (bench/python/bench.py: per-call overhead, floquet_many
## against the CLI sweep, a million-row table into polars); figures go to BENCHMARKS.md.
.PHONY: bench-python
bench-python: build python
	$(VPY) bench/python/bench.py --bin $(abspath $(BIN))

$(VENV)/.peers:
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --quiet --disable-pip-version-check $(PEERDEPS)
	touch $@

## Ours against SciPy (solve_ivp DOP853), JAX + diffrax and ode_solvers on the shared
## points bench/peers/points.json, one table printed and written to BENCHMARKS.md.
compare: $(VENV)/.peers
	CARGO="$(CARGO)" $(VPY) bench/peers/compare.py

## Criterion benchmarks (figures go to BENCHMARKS.md).
bench:
	$(CARGO) bench --workspace

clean:
	$(CARGO) clean
	rm -rf $(VENV)

## A sharded sweep on a real one-node Slurm on localhost (slurm/check.sh: installs Slurm and
## munge from Debian's packages when missing, as root; exit 77 when it cannot).
.PHONY: slurm-check
slurm-check: build $(VENV)/.stamp
	KIRCHHOFF=$(BIN) PYTHON=$(VPY) bash slurm/check.sh

## A fresh `kirchhoff zones` and `kirchhoff atlas` report.html opened from file:// in headless Chromium (Debian's
## package, installed when missing, as root: tests/browser/chromium.sh; $CHROMIUM if set; a user
## who is not root and has none gets one line "browser check skipped: …" and a pass): no console errors or
## exceptions, no network request, figures drawn, no two texts of a figure overlapping and
## none outside it, tables with the Parquet tables' rows, sorting by every numeric column
## (tests/browser/check_report.py); the same figure checks on every SVG figure of zones,
## orbits, a small atlas, the structure diagram around the paper's body
## (sweeps/structure-paper.toml), trajectory, pure --range, poincare and ensemble; then the
## checker must find every kind of failure in a deliberately broken report and figure.
.PHONY: browser-check
BROWSER_OUT := $(TARGET)/browser-check
browser-check: build $(VENV)/.stamp
	@CHROMIUM=$$(bash tests/browser/chromium.sh) || { rc=$$?; [ $$rc -eq 77 ] && exit 0; exit $$rc; }; \
	export CHROMIUM; \
	set -e; rm -rf $(BROWSER_OUT); \
	$(BIN) orbits --out $(BROWSER_OUT) > /dev/null; \
	$(VPY) tests/browser/check_report.py $(BROWSER_OUT)/orbits-report.html --figures 3 --tables 3 \
		--rows t-events=$(BROWSER_OUT)/orbit-events.parquet; \
	$(BIN) zones --out $(BROWSER_OUT) > /dev/null; \
	$(VPY) tests/browser/check_report.py $(BROWSER_OUT)/report.html --figures 1 --tables 2 \
		--rows t-zones=$(BROWSER_OUT)/zones.parquet \
		--rows t-boundaries=$(BROWSER_OUT)/zone-boundaries.parquet; \
	$(BIN) atlas tests/browser/atlas.toml --out $(BROWSER_OUT)/atlas > /dev/null; \
	$(VPY) tests/browser/check_report.py $(BROWSER_OUT)/atlas/report.html --figures 2 --tables 2 \
		--rows t-bodies=$(BROWSER_OUT)/atlas/atlas-bodies.parquet; \
	$(BIN) atlas sweeps/structure-paper.toml --out $(BROWSER_OUT)/structure > /dev/null 2>&1; \
	$(BIN) trajectory --figure tcflipreg --t-end 100 --samples 2001 \
		--out $(BROWSER_OUT)/trajectory.parquet --plot $(BROWSER_OUT)/trajectory.svg > /dev/null; \
	$(BIN) pure --axis all --range -3,3,61 --out $(BROWSER_OUT)/pure.parquet \
		--plot $(BROWSER_OUT)/pure.svg > /dev/null; \
	$(BIN) poincare --figure zone7fol:darkgrey --t-end 500 --plane l_a=0 \
		--out $(BROWSER_OUT)/poincare.parquet --plot $(BROWSER_OUT)/poincare.svg > /dev/null; \
	$(BIN) ensemble sweeps/ensemble-zone7.toml --out $(BROWSER_OUT) --plot-format svg > /dev/null; \
	for f in $(BROWSER_OUT)/*.svg $(BROWSER_OUT)/atlas/*.svg $(BROWSER_OUT)/structure/*.svg; do \
		$(VPY) tests/browser/check_report.py $$f --figures 1; \
	done; \
	$(VPY) tests/browser/check_report.py tests/browser/broken-report.html \
		--figures 3 --tables 1 --rows t-x=3 \
		--expect-failures exception,console-error,network,figure,glyph,layout,table,sort; \
	$(VPY) tests/browser/check_report.py tests/browser/broken-figure.svg --figures 1 \
		--expect-failures layout
