# The README's two commands are `make reproduce` and `make test`; both do all set-up themselves.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
CONTROLLER ?= proposed
SWEEP_ROOT := runs/table1
# Latest sweep directory (by modification time), for `make report`.
LATEST = $(shell ls -dt $(SWEEP_ROOT)/*/ 2>/dev/null | head -n 1)

RERUN := $(VENV)/bin/rerun
# `make view` opens $(RUN)/run.rrd when RUN is given, else the latest sweep merged into one file.
RUN ?=
VIEWER_ARGS ?=

.PHONY: install reproduce test test-all run report view merge-rrd sweep resume lint bench bench-compare mutation clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,global]'
	touch $(STAMP)

## Run every Table I row (all initial-guess strategies, and the globally optimal MPC) and write
## reports/. GLOBAL=off leaves out the global rows (they need gurobipy and its licence).
GLOBAL ?= on
reproduce: $(STAMP)
	@d="$(SWEEP_ROOT)/$$(date +%Y-%m-%d_%H-%M-%S)"; \
	$(PY) -m mgmpc -m experiment=table1 hydra.sweep.dir="$$d/local" \
		hydra.callbacks.aggregate.enabled=false && \
	$(if $(filter off,$(GLOBAL)),true,$(PY) -m mgmpc -m experiment=table1_global \
		hydra.sweep.dir="$$d/global" hydra.callbacks.aggregate.enabled=false) && \
	$(PY) -m mgmpc.report "$$d" --out reports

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

## Open the latest sweep in the Rerun viewer, every run merged (one run: make view RUN=<run dir>).
## Without a display: make view VIEWER_ARGS=--web-viewer (browser viewer on http://localhost:9090).
view: $(STAMP)
	@$(if $(RUN),,$(MAKE) --no-print-directory -s merge-rrd)
	@f="$(if $(RUN),$(RUN)/run.rrd,$(LATEST)sweep.rrd)"; \
	test -f "$$f" || { echo "make view: $$f not found" >&2; exit 1; }; \
	echo "$(RERUN) $(VIEWER_ARGS) $$f"; $(RERUN) $(VIEWER_ARGS) "$$f"

## Merge every run.rrd of the latest sweep into <sweep>/sweep.rrd (what `make view` opens).
merge-rrd: $(STAMP)
	@d="$(LATEST)"; test -n "$$d" || { echo "make: no sweep under $(SWEEP_ROOT)/" >&2; exit 1; }; \
	set -- $$(find "$$d" -name run.rrd | sort); test -f "$$1" || { echo "make: no run.rrd under $$d" >&2; exit 1; }; \
	RUST_LOG=warn $(RERUN) rrd merge -o "$${d}sweep.rrd.tmp" "$$@" && mv "$${d}sweep.rrd.tmp" "$${d}sweep.rrd" && \
	echo "merged $$# runs into $${d}sweep.rrd"

## Benchmarks (pytest-benchmark, benchmarks/): single OCP solves and 50-step closed loops per
## Table I row x backend, horizon scaling; saves the run and renders reports/bench.md.
BENCH_DIR  := reports/bench
# Every backend but IPOPT is single-threaded; IPOPT's OpenBLAS is pinned to one thread too (its
# default two threads on this shared 2-core machine slowed it by up to 2x under load).
BENCH_ENV  := OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
# The gate's benchmarks (single solves, closed loops) run first, in a fresh process, in `make bench`
# as in `make bench-compare`: what ran before a benchmark moves its time (sqp's single solves ran
# 11-19 % slower in a fresh process than after the studies' long-horizon solves).
BENCH_GATE  := benchmarks/test_bench_solve.py benchmarks/test_bench_loop.py
BENCH_FILES := $(BENCH_GATE) $(filter-out $(BENCH_GATE),$(sort $(wildcard benchmarks/test_bench_*.py)))
BENCH_OPTS := -v -p no:cacheprovider -o addopts=--strict-markers --benchmark-only \
	--benchmark-storage=file://$(BENCH_DIR)/storage --benchmark-sort=fullname \
	--benchmark-columns=min,median,mean,max,rounds
bench: $(STAMP)
	$(BENCH_ENV) $(PY) -m pytest $(BENCH_FILES) $(BENCH_OPTS) --benchmark-autosave \
		--benchmark-json=$(BENCH_DIR)/latest.json
	$(PY) -m mgmpc.report.bench $(BENCH_DIR)/latest.json

## The regression gate: single solves and closed loops (every row x backend) against the last
## saved run (reports/bench/latest.json, from `make bench`); fails on a median regression over
## 10 %, raw and in units of a calibration workload timed around every round
## (mgmpc/report/regression.py), that a re-run of the flagged benchmarks confirms.
GATE_THRESHOLD ?= 10
GATE_ARGS  := --baseline $(BENCH_DIR)/latest.json --threshold $(GATE_THRESHOLD)
bench-compare: $(STAMP)
	$(BENCH_ENV) $(PY) -m pytest $(BENCH_GATE) $(BENCH_OPTS) --benchmark-json=$(BENCH_DIR)/compare.json
	@$(PY) -m mgmpc.report.regression $(BENCH_DIR)/compare.json $(GATE_ARGS) \
		--flagged $(BENCH_DIR)/flagged.txt; rc=$$?; \
	if [ $$rc -eq 1 ]; then \
		echo "bench-compare: re-running the flagged benchmarks once to confirm"; \
		$(BENCH_ENV) $(PY) -m pytest $$(cat $(BENCH_DIR)/flagged.txt) $(BENCH_OPTS) \
			--benchmark-json=$(BENCH_DIR)/confirm.json && \
		$(PY) -m mgmpc.report.regression $(BENCH_DIR)/confirm.json $(GATE_ARGS); \
	else exit $$rc; fi

## A preset of conf/experiment/ and its report in reports/$(EXP)/:
##   make sweep EXP=montecarlo [JOBS=2] [SWEEP_DIR=runs/montecarlo/<stamp>] [ARGS='k=v ...']
## Re-running with the SWEEP_DIR of an interrupted sweep finishes only its missing runs.
EXP  ?= table1
JOBS ?=
ARGS ?=
ifeq ($(SWEEP_DIR),)
SWEEP_DIR := runs/$(EXP)/$(shell date +%Y-%m-%d_%H-%M-%S)
endif
sweep: $(STAMP)
	$(PY) -m mgmpc -m experiment=$(EXP) hydra.sweep.dir=$(SWEEP_DIR) \
		hydra.callbacks.aggregate.out=reports/$(EXP) \
		$(if $(JOBS),hydra/launcher=joblib hydra.launcher.n_jobs=$(JOBS)) $(ARGS)

## Resume the latest sweep of a preset: make resume EXP=montecarlo
resume: $(STAMP)
	@d=$$(ls -dt runs/$(EXP)/*/ 2>/dev/null | head -n 1); \
	test -n "$$d" || { echo "make resume: no sweep under runs/$(EXP)/" >&2; exit 1; }; \
	$(MAKE) --no-print-directory sweep EXP=$(EXP) SWEEP_DIR=$${d%/} JOBS=$(JOBS) ARGS="$(ARGS)"

## Mutation testing of the core (mutmut; not part of `make test`): every core module, or one with
## MODULE=certificate (MODULE=report/tables for the report's tables). Results per module in
## reports/mutation/, survivors and equivalent mutants in reports/mutation.md.
MODULE ?=
mutation: $(STAMP)
	$(PY) tools/mutation.py run $(MODULE)

lint: $(STAMP)
	$(PY) -m ruff check mgmpc tests benchmarks tools
	$(PY) -m ruff format --check mgmpc tests benchmarks tools

clean:
	rm -rf runs outputs multirun mutants .pytest_cache .ruff_cache .hypothesis .benchmarks
