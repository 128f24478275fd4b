# The README's two commands are `make reproduce` and `make test`; both do all set-up themselves.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
CONTROLLER ?= proposed
SWEEP_ROOT := runs/table1
# The latest sweep directory (by modification time), found by the recipes' shell. Paths found on
# disk or given by the user reach the shell only as variables expanded inside double quotes,
# never as recipe text: a directory named `$$(…)` is a name, not a command.
LATEST_SH = $$(ls -dt $(SWEEP_ROOT)/*/ 2>/dev/null | head -n 1)

RERUN := $(VENV)/bin/rerun
# `make view` opens $(RUN)/run.rrd when RUN is given, else the latest sweep merged into one file.
RUN ?=
VIEWER_ARGS ?=
EXP  ?=
JOBS ?=
ARGS ?=
SWEEP_DIR ?=
export CONTROLLER RUN VIEWER_ARGS EXP JOBS ARGS SWEEP_DIR

LOCAL_SLURM_CONF := $(or $(MGMPC_SLURM_DIR),/var/lib/mgmpc-slurm)/etc/slurm.conf

.PHONY: install lock reproduce test test-all test-slurm slurm-up slurm-down run report view merge-rrd screenshot sweep search resume lint docs bench bench-compare mutation clean

## The exact versions and hashes of every package, extras dev, global and docs included
## (requirements.lock, from the ranges in pyproject.toml): `make reproduce` runs on the same
## packages everywhere. The project itself goes in editable, without dependencies; pip check then
## fails on a dependency of pyproject.toml that the lock lacks (run make lock).
LOCK := requirements.lock
install: $(STAMP)

## One install at a time (two `make reproduce` at once in one clone ran two pip installs into one
## .venv, and one failed half-way): the second waits for the first's lock, then finds it done.
$(STAMP): pyproject.toml $(LOCK)
	@mkdir -p $(VENV); flock $(VENV)/.install.lock sh -ec '\
		if [ $(STAMP) -nt pyproject.toml ] && [ $(STAMP) -nt $(LOCK) ]; then exit 0; fi; \
		echo "installing into $(VENV)"; \
		$(PYTHON) -m venv $(VENV); \
		$(PY) -m pip install --quiet --upgrade pip; \
		$(PY) -m pip install --quiet --require-hashes --no-deps -r $(LOCK); \
		$(PY) -m pip install --quiet --no-deps -e .; \
		$(PY) -m pip check; \
		touch $(STAMP)'

## Regenerate requirements.lock after a change to the dependencies of pyproject.toml, with uv
## installed for this alone in a temporary directory. Versions already in the lock stay unless
## asked: make lock LOCK_ARGS=--upgrade (everything) or LOCK_ARGS='--upgrade-package numpy'.
UV_VERSION ?= 0.13.15
LOCK_ARGS ?=
lock:
	@t=$$(mktemp -d); trap 'rm -rf "$$t"' EXIT; \
	$(PYTHON) -m venv "$$t" && "$$t/bin/pip" install --quiet "uv==$(UV_VERSION)" && \
	"$$t/bin/uv" pip compile pyproject.toml --extra dev --extra global --extra docs --universal \
		--generate-hashes --custom-compile-command 'make lock' --quiet $(LOCK_ARGS) -o $(LOCK)

## Run every Table I row (all initial-guess strategies, and the globally optimal MPC) and write
## reports/ and the README block (the only targets that write them: python -m mgmpc.report alone
## writes next to the sweep). GLOBAL=off leaves out the global rows (gurobipy and its licence).
## Batch mode (hydra/sweeper=batch: the same records, Hydra's set-up once per task): the 28 local
## runs in two tasks of 14 on two joblib workers, the 7 global rows in one task beside them
## (their log: <sweep>/global.log): three processes of about equal work on the two cores.
## Ctrl-C reaches all (mgmpc handles SIGINT itself, also in the background). Each reproduce gets a
## directory of its own (a second in the same second: <stamp>-<pid>): two at once in one clone
## once shared one, the second refused by its lock after truncating the first's global.log.
GLOBAL ?= on
LOCAL_TASKS := hydra/sweeper=batch hydra.sweeper.runs_per_task=14 hydra/launcher=joblib \
	hydra.launcher.n_jobs=2
ONE_TASK := hydra/sweeper=batch hydra.sweeper.runs_per_task=28
reproduce: $(STAMP)
	@d="$(SWEEP_ROOT)/$$(date +%Y-%m-%d_%H-%M-%S)"; mkdir -p "$(SWEEP_ROOT)"; \
	mkdir "$$d" 2>/dev/null || { d="$$d-$$$$"; mkdir "$$d" || exit 1; }; g=0; \
	$(if $(filter off,$(GLOBAL)),, \
	echo "make reproduce: the globally optimal rows run beside, log in $$d/global.log"; \
	MGMPC_PROGRESS=off $(PY) -m mgmpc -m experiment=table1_global "hydra.sweep.dir=$$d/global" \
		$(ONE_TASK) hydra.callbacks.aggregate.enabled=false > "$$d/global.log" 2>&1 & g=$$!;) \
	$(PY) -m mgmpc -m experiment=table1 "hydra.sweep.dir=$$d/local" $(LOCAL_TASKS) \
		hydra.callbacks.aggregate.enabled=false; l=$$?; s=0; \
	if [ $$g -ne 0 ]; then wait $$g; s=$$?; \
		if [ $$s -ne 0 ]; then w=failed; [ $$s -eq 130 ] && w="were interrupted"; \
			echo "make reproduce: the global rows $$w ($$d/global.log):" >&2; \
			tail -n 5 "$$d/global.log" >&2; fi; fi; \
	test $$l -eq 0 -a $$s -eq 0 || exit 1; \
	$(PY) -m mgmpc.report "$$d" --reference reports --readme README.md

## Fast test suite (slow tests and benchmarks skipped) on TEST_JOBS workers (pytest-xdist), a
## test file to a worker (its module fixtures built once); TEST_JOBS=0 runs in this process.
## BLAS single-threaded as in `make bench`: the dense backends' (fmincon_like, slsqp) small
## factorisations ran 10-30x slower with OpenBLAS threads competing for the 2 shared cores.
TEST_JOBS ?= 2
TEST_OPTS = -n $(TEST_JOBS) --dist loadfile
test: $(STAMP)
	$(BENCH_ENV) $(PY) -m pytest $(TEST_OPTS)

## Every test, the slow ones included (minutes each: end-to-end sweeps, SLURM's when its local
## cluster is up); for CI on a schedule.
test-all: $(STAMP)
	$(BENCH_ENV) $(PY) -m pytest $(TEST_OPTS) -m ''

## A single-node SLURM cluster on this machine (scripts/slurm-local; root, installs slurm-wlm and
## munge with apt if missing), the tests that sweep through it, and its take-down.
slurm-up:
	scripts/slurm-local up

slurm-down:
	scripts/slurm-local down

test-slurm: $(STAMP)
	SLURM_CONF=$(LOCAL_SLURM_CONF) $(PY) -m pytest -v -m slow -p no:cacheprovider tests/jobs/test_slurm.py \
		'tests/test_sweeps.py::test_sweep_in_a_terminal_through_every_launcher[submitit_slurm]'

## One closed loop: make run CONTROLLER=gran
run: $(STAMP)
	$(PY) -m mgmpc "controller=$$CONTROLLER"

## Rebuild reports/ (and the README block) from the latest Table I sweep, if it is whole.
report: $(STAMP)
	@d="$(LATEST_SH)"; test -n "$$d" || { echo "make: no sweep under $(SWEEP_ROOT)/" >&2; exit 1; }; \
	$(PY) -m mgmpc.report "$${d%/}" --reference reports --readme README.md

## Open the latest sweep in the Rerun viewer, every run merged (one run: make view RUN=<run dir>).
## Without a display: make view VIEWER_ARGS=--web-viewer (browser viewer on http://localhost:9090).
view: $(STAMP)
	@if [ -n "$$RUN" ]; then f="$$RUN/run.rrd"; else \
	$(MAKE) --no-print-directory -s merge-rrd || exit 1; d="$(LATEST_SH)"; f="$${d}sweep.rrd"; fi; \
	test -f "$$f" || { echo "make view: $$f not found" >&2; exit 1; }; \
	set -f; echo "$(RERUN) $$VIEWER_ARGS $$f"; $(RERUN) $$VIEWER_ARGS "$$f"

## Merge every run.rrd of the latest sweep into <sweep>/sweep.rrd (what `make view` opens).
merge-rrd: $(STAMP)
	@d="$(LATEST_SH)"; test -n "$$d" || { echo "make: no sweep under $(SWEEP_ROOT)/" >&2; exit 1; }; \
	n=$$(find "$$d" -name run.rrd | wc -l); test "$$n" -gt 0 || { echo "make: no run.rrd under $$d" >&2; exit 1; }; \
	find "$$d" -name run.rrd -print0 | sort -z | RUST_LOG=warn xargs -0 "$(RERUN)" rrd merge -o "$${d}.sweep.rrd.tmp" && \
	mv "$${d}.sweep.rrd.tmp" "$${d}sweep.rrd" && echo "merged $$n runs into $${d}sweep.rrd"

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
## (mgmpc/report/bench/regression.py), that a re-run of the flagged benchmarks confirms.
GATE_THRESHOLD ?= 10
GATE_ARGS  := --baseline $(BENCH_DIR)/latest.json --threshold $(GATE_THRESHOLD)
bench-compare: $(STAMP)
	$(BENCH_ENV) $(PY) -m pytest $(BENCH_GATE) $(BENCH_OPTS) --benchmark-json=$(BENCH_DIR)/compare.json
	@$(PY) -m mgmpc.report.bench.regression $(BENCH_DIR)/compare.json $(GATE_ARGS) \
		--flagged $(BENCH_DIR)/flagged.txt; rc=$$?; \
	if [ $$rc -eq 1 ]; then \
		echo "bench-compare: re-running the flagged benchmarks once to confirm"; \
		$(BENCH_ENV) $(PY) -m pytest $$(cat $(BENCH_DIR)/flagged.txt) $(BENCH_OPTS) \
			--benchmark-json=$(BENCH_DIR)/confirm.json && \
		$(PY) -m mgmpc.report.bench.regression $(BENCH_DIR)/confirm.json $(GATE_ARGS); \
	else exit $$rc; fi

## A picture of the Rerun view of the latest Table I sweep (or SWEEP=<dir>): Rerun's web viewer
## in headless Chromium (apt install chromium), written to reports/rerun.png.
SWEEP ?=
export SWEEP
screenshot: $(STAMP)
	@d="$${SWEEP:-$(LATEST_SH)}"; test -n "$$d" || { echo "make: no sweep under $(SWEEP_ROOT)/" >&2; exit 1; }; \
	$(PY) -m mgmpc.report.screenshot "$${d%/}"

## A preset of conf/experiment/ and its report:
##   make sweep EXP=montecarlo [JOBS=2] [SWEEP_DIR=runs/montecarlo/<stamp>] [ARGS='k=v ...']
## The report goes to reports/$(EXP)/ only for the whole preset with every run verified; a
## narrowed or partial sweep (any ARGS that change the runs) reports into <sweep dir>/report.
## ARGS is split at spaces into Hydra overrides and not evaluated by the shell (no quotes,
## globs or $$(...) inside it). Re-running with the SWEEP_DIR of an interrupted sweep finishes
## only its missing runs.
define run_sweep
set -f; if [ -z "$$EXP" ]; then echo "make: which preset? EXP=<name of conf/experiment/*.yaml>" >&2; exit 2; fi; \
if [ "$$EXP" = table1 ]; then echo "make: Table I (its local and global rows, reports/) is make reproduce; make sweep takes the other presets" >&2; exit 2; fi; \
jobs=; if [ -n "$$JOBS" ]; then jobs="hydra/launcher=joblib hydra.launcher.n_jobs=$$JOBS"; fi; \
$(PY) -m mgmpc -m "experiment=$$EXP" "hydra.sweep.dir=$$d" \
	"hydra.callbacks.aggregate.reference=reports/$$EXP" $$jobs $$ARGS
endef
sweep: $(STAMP)
	@d="$${SWEEP_DIR:-runs/$$EXP/$$(date +%Y-%m-%d_%H-%M-%S)}"; $(run_sweep)

## Horizon search (docs/horizon-search.md): make search [SCENARIO=vehicle] [SWEEP_DIR=...]; the
## report goes to reports/horizon_search[_vehicle]/ for the whole preset, as with make sweep.
## An interrupted search resumes with make resume EXP=horizon_search[_vehicle].
SCENARIO ?= paper
search: $(STAMP)
	@EXP=horizon_search$(if $(filter-out paper,$(SCENARIO)),_$(SCENARIO)); \
	d="$${SWEEP_DIR:-runs/$$EXP/$$(date +%Y-%m-%d_%H-%M-%S)}"; $(run_sweep)

## Resume the latest sweep of a preset: make resume EXP=montecarlo
resume: $(STAMP)
	@test -n "$$EXP" || { echo "make resume: which preset? make resume EXP=<name>" >&2; exit 2; }; \
	d=$$(ls -dt runs/"$$EXP"/*/ 2>/dev/null | head -n 1); \
	test -n "$$d" || { echo "make resume: no sweep under runs/$$EXP/" >&2; exit 1; }; \
	d="$${d%/}"; $(run_sweep)

## Mutation testing of the core (mutmut; not part of `make test`): every core module, or one with
## MODULE=certificate (MODULE=report/tables for the report's tables). Results per module in
## reports/mutation/, survivors and equivalent mutants in reports/mutation.md.
MODULE ?=
mutation: $(STAMP)
	$(PY) tools/mutation.py run $(MODULE)

## ruff, and the one-way imports of the package (import-linter's contracts in pyproject.toml)
lint: $(STAMP)
	$(PY) -m ruff check mgmpc hydra_plugins tests benchmarks tools
	$(PY) -m ruff format --check mgmpc hydra_plugins tests benchmarks tools
	$(VENV)/bin/lint-imports --no-logo

## The documentation site (docs/, mkdocs.yml) into site/; --strict: a broken link or a missing
## API reference fails the build
## (MkDocs and its plugins are in the lock: make install installs them)
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

clean:
	rm -rf runs outputs multirun mutants site .pytest_cache .ruff_cache .hypothesis .benchmarks
