# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test venv lint typecheck unit clean bench tools

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,dask]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/shm demo

lint: $(STAMP)
	$(BIN)/ruff check shm simulator pipelines tests benchmarks docs/tools

typecheck: $(STAMP)
	$(BIN)/mypy

# Two workers on the 2-core machine, each file (or group of files sharing a session fixture) on one
# worker; then the tests marked `serial` alone (timing tolerances, the fixed ports of docs/usage.md).
# One BLAS thread per process: two workers with a thread per core each would thrash.
unit: $(STAMP)
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2 --dist loadgroup -m "not serial"
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -m serial

# promtool (Debian's prometheus package) checks the exported alert rules in the tests.
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
tools:
	@command -v promtool >/dev/null 2>&1 || { \
	  export DEBIAN_FRONTEND=noninteractive; \
	  $(SUDO) apt-get install -y -q --no-install-recommends prometheus >/dev/null 2>&1 || \
	  { $(SUDO) apt-get update -q >/dev/null && $(SUDO) apt-get install -y -q --no-install-recommends prometheus >/dev/null; }; }
	@command -v promtool >/dev/null 2>&1 || { echo "promtool could not be installed" >&2; exit 1; }

# pytest exits 5 when it collects nothing; `make` treats any non-zero exit as failure, so an empty
# suite cannot pass silently.
test: $(STAMP) tools lint typecheck unit

bench: $(STAMP)
	for f in benchmarks/bench_*.py; do $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .mypy_cache .ruff_cache
