# discforce: set-up, demo and tests on a fresh machine.
#   make demo   create .venv, build the package, run the paper's settings into demo-out/ (analytical,
#               and one quick-scale DEM run)
#   make test   create .venv, build the package, run cargo test and pytest
#   make test-long  the checks that need many full scenario runs (minutes each; not in make test)
#   make bench  throughput benchmarks (prints figures; not part of the tests)
PY      ?= python3
VENV    := .venv
VPY     := $(VENV)/bin/python
STAMP   := $(VENV)/.discforce-installed
DEMO    ?= demo-out
RUST_SRC := $(shell find crates -name '*.rs' -o -name Cargo.toml 2>/dev/null) Cargo.toml pyproject.toml

.PHONY: demo test test-rust test-python test-long bench clean

$(VPY):
	$(PY) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip

# Rebuilt only when a Rust source or the build configuration changed; Python is installed editable.
$(STAMP): $(VPY) $(RUST_SRC)
	$(VPY) -m pip install -q -e ".[test,study]"
	touch $(STAMP)

# The analytical model's eight settings, then one DEM setting at the quick scale (examples/README.md:
# a 750 x 500 x 150 mm bin of 15 mm spheres; bed and run take a few minutes on 2 cores).
demo: $(STAMP)
	$(VENV)/bin/discforce paper --out $(DEMO)
	$(VENV)/bin/discforce dem run examples/paper/quick/sweep45-tilt0.toml --out $(DEMO)/dem-quick-sweep45-tilt0 --overwrite

test: $(STAMP) test-rust test-python

test-rust:
	cargo test --release -p dem-geometry -p dem

test-python: $(STAMP)
	$(VPY) -m pytest -q -m "not long"

# Checks that need many full scenario runs (the travelling window against no window at the quick
# scale, twelve runs): about ten minutes on 2 cores, so not part of `make test` (CI's 20-minute budget).
test-long: $(STAMP)
	$(VPY) -m pytest -q -m long

bench: $(STAMP)
	$(VPY) benchmarks/analytical_speed.py
	$(VPY) benchmarks/dem_throughput.py --threads 1

clean:
	rm -rf $(VENV) target
