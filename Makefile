# The README's two commands are `make reproduce` and `make test`; both do all set-up themselves.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
CONTROLLER ?= proposed
SWEEP_ROOT := runs/table1
# Latest sweep directory (by modification time), for `make report`.
LATEST = $(shell ls -dt $(SWEEP_ROOT)/*/ 2>/dev/null | head -n 1)

.PHONY: install reproduce test test-all run report lint bench clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

## Run every Table I row (all initial-guess strategies) and write reports/.
reproduce: $(STAMP)
	$(PY) -m mgmpc -m experiment=table1
	$(PY) -m mgmpc.report $$(ls -dt $(SWEEP_ROOT)/*/ | head -n 1)

## Fast test suite (slow tests and benchmarks skipped).
test: $(STAMP)
	$(PY) -m pytest -q

test-all: $(STAMP)
	$(PY) -m pytest -q -m ''

## One closed loop: make run CONTROLLER=gran
run: $(STAMP)
	$(PY) -m mgmpc controller=$(CONTROLLER)

## Rebuild reports/ from the latest sweep.
report: $(STAMP)
	$(PY) -m mgmpc.report $(LATEST)

lint: $(STAMP)
	$(PY) -m ruff check mgmpc tests
	$(PY) -m ruff format --check mgmpc tests

clean:
	rm -rf runs outputs multirun .pytest_cache .ruff_cache .hypothesis .benchmarks
