# slew: `make` builds, `make test` is the whole check CI runs, `make pipeline` runs `slew diff`
# (case F against case G) on the dissertation's cases, `make bench` measures, `make regression`
# checks that every fixture's plans are still the recorded ones.
CARGO ?= cargo
SLEW := target/release/slew
OUT ?= out

.PHONY: all build test fuzz rooms regression regression-run regression-record bench pipeline survey survey-exhaustive survey-mission table python-env python-test basilisk fmt clippy clean

all: build

build:
	$(CARGO) build --release --locked

# Tests run the real solvers, so they are built optimised (profile.test has opt-level 3 and
# --release shares the build with `make build`).
test: rooms
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --release --locked -- -D warnings
	$(CARGO) test --workspace --release --locked
	$(CARGO) run --release --locked -q -p slew-lgl --example double_integrator
	$(CARGO) run --release --locked -q -p slew-swarm --example rosenbrock
	$(CARGO) doc --workspace --no-deps --locked -q
	$(MAKE) regression
	$(MAKE) python-test

# The Python package (docs/python.md): a virtual environment in $(VENV) with maturin, pytest,
# numpy and Dask from the Python package index, `pip install .` (the native module built by
# maturin from bindings/python), then the package's tests against the command line's answers.
VENV ?= .venv
PY := $(VENV)/bin/python
PY_TOOLS := "maturin>=1.5,<2" "pytest>=7" "numpy>=1.21" "dask[distributed]>=2023.1"
python-env:
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check $(PY_TOOLS)
	$(PY) -m pip install -q --disable-pip-version-check .

python-test: build python-env
	$(CARGO) fmt --manifest-path bindings/python/Cargo.toml -- --check
	$(CARGO) clippy --manifest-path bindings/python/Cargo.toml --release --locked -- -D warnings
	SLEW_BIN=$(SLEW) $(PY) -m pytest -q tests/python

# A slew-time table: every ordered pair of fixtures/catalogue/sky_10.json's ten targets (90
# slews) into $(OUT)/table.csv, resumed if it is there (docs/table.md).
CATALOGUE ?= fixtures/catalogue/sky_10.json
table: build
	@mkdir -p $(OUT)
	$(SLEW) table $(CATALOGUE) --out $(OUT)/table.csv

# Case B's plan flown in Basilisk (examples/python/fly_in_basilisk.py; `pip install bsk`).
basilisk: build python-env
	$(PY) -m pip install -q --disable-pip-version-check "bsk>=2.5"
	@mkdir -p $(OUT)/basilisk
	$(SLEW) pipeline fixtures/cases/case_b.json --seed 1 --out-dir $(OUT)/basilisk
	$(PY) examples/python/fly_in_basilisk.py $(OUT)/basilisk/case_b/plan.json

# The scenario fuzz (tests/fuzz.rs) at length: FUZZ_CASES mutated fixtures, each refused as bad
# input or planned to finite outputs.
FUZZ_CASES ?= 100000
FUZZ_SEED ?= $(shell date +%s)
fuzz:
	PROPTEST_CASES=$(FUZZ_CASES) FUZZ_SEED=$(FUZZ_SEED) $(CARGO) test --release --locked --test fuzz

# No import circles in src/ and no arrow from a lower room to a higher one (docs/architecture.md).
rooms:
	python3 tools/check_rooms.py src
	python3 tools/check_rooms.py stages/lgl/src
	python3 tools/check_rooms.py stages/swarm/src

# The plans of every fixture (`slew pipeline` on fixtures/cases, fixtures/random and
# fixtures/mission, and `make pipeline`) against the recorded fingerprints: tf, status, switch
# times, segments, executed plan, to 1e-12 on the processor they were recorded on (1e-6
# elsewhere, as the tool says).
# After a change that is meant to change plans, `make regression-record` and
# say why in the commit.
REGRESSION := $(OUT)/regression
regression: regression-run
	python3 tools/plan_fingerprint.py compare $(REGRESSION) fixtures/regression/plans.json

regression-run: build
	@rm -rf $(REGRESSION) && mkdir -p $(REGRESSION)
	@$(SLEW) pipeline fixtures/cases fixtures/random fixtures/mission --out-dir $(REGRESSION)/fixtures > $(REGRESSION)/log.txt 2>&1
	@$(MAKE) -s pipeline OUT=$(REGRESSION)/make_pipeline >> $(REGRESSION)/log.txt 2>&1

regression-record: regression-run
	python3 tools/plan_fingerprint.py record $(REGRESSION) fixtures/regression/plans.json

# The stage-one kernel, a full case B run and stage two's fixtures; then scenario file to plan
# over the corpus's first 20 slews (p50, p95, max; `make survey` for all 200).
BENCH_CORPUS ?= $(wildcard fixtures/corpus/slew_00*.json fixtures/corpus/slew_01*.json)
bench: build
	$(SLEW) bench --scenario fixtures/cases/case_b.json
	@echo
	@$(SLEW) survey $(BENCH_CORPUS) 2>/dev/null | tail -n 12

# The pipeline on the 200-slew corpus (fixtures/corpus, drawn by `slew corpus --count 200 --seed
# 2026` before any tuning on it): the table in $(OUT)/survey.md, every slew in
# $(OUT)/survey.json (docs/survey.md), each tf compared with the best of the exhaustive runs
# kept in $(CORPUS)/reference/ (`make survey-exhaustive` makes them again). About an hour on
# two cores.
CORPUS ?= fixtures/corpus
REFERENCES ?= $(wildcard $(CORPUS)/reference/*.json)
survey: build
	@mkdir -p $(OUT)
	$(SLEW) survey $(CORPUS) $(foreach r,$(REFERENCES),--reference $(r)) --out $(OUT)/survey.json > $(OUT)/survey.md
	@tail -n 11 $(OUT)/survey.md

# The same with every slew planned a second time, exhaustively (every route, both ways round,
# no race, the swarm at 500 x 3000, a finer first mesh): the reference `make survey` compares
# with. Several hours on two cores; $(CORPUS)/reference/ holds its output in parts of 20 slews.
survey-exhaustive: build
	@mkdir -p $(OUT)
	$(SLEW) survey $(CORPUS) --exhaustive --out $(OUT)/survey-exhaustive.json > $(OUT)/survey-exhaustive.md
	@tail -n 11 $(OUT)/survey-exhaustive.md

# The same on the 40 mission slews (`slew corpus --count 40 --seed 2026 --mission`, frozen in
# fixtures/mission-corpus): trackers, keep-in antennas, rate limits, roll-free targets.
MISSION_CORPUS ?= fixtures/mission-corpus
survey-mission: build
	@mkdir -p $(OUT)
	$(SLEW) survey $(MISSION_CORPUS) --out $(OUT)/survey-mission.json > $(OUT)/survey-mission.md
	@tail -n 9 $(OUT)/survey-mission.md

# `slew diff` (not `slew pipeline`): the guess-vs-no-guess comparison (the dissertation's cases
# F and G) on case FG, case B and the Bilimoria-Wie slew, one folder each under $(OUT) with the
# guess, both plans, diff.json, diff.md and plots; the tables are printed.
PIPELINE_CASES := case_fg case_b bw180
pipeline: build
	@mkdir -p $(OUT)
	@for c in $(PIPELINE_CASES); do \
		$(SLEW) diff fixtures/cases/$$c.json --seed 1 --out-dir $(OUT)/$$c || exit $$?; \
		echo; \
	done

fmt:
	$(CARGO) fmt --all
	$(CARGO) fmt --manifest-path bindings/python/Cargo.toml

clippy:
	$(CARGO) clippy --workspace --all-targets --release -- -D warnings

clean:
	$(CARGO) clean
	rm -rf $(OUT) $(VENV) bindings/python/target
