# slew: `make` builds, `make test` is the whole check CI runs, `make pipeline` plans the
# dissertation's cases, `make bench` measures.
CARGO ?= cargo
SLEW := target/release/slew
OUT ?= out

.PHONY: all build test bench pipeline fmt clippy clean

all: build

build:
	$(CARGO) build --release --locked

# Tests run the real solvers, so they are built optimised (profile.test has opt-level 3 and
# --release shares the build with `make build`).
test:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --release --locked -- -D warnings
	$(CARGO) test --workspace --release --locked
	$(CARGO) run --release --locked -q -p slew-lgl --example double_integrator
	$(CARGO) run --release --locked -q -p slew-swarm --example rosenbrock

bench: build
	$(SLEW) bench --scenario fixtures/cases/case_b.json

# The guess-vs-no-guess comparison (the dissertation's cases F and G) on case FG, case B and
# the Bilimoria-Wie slew: one folder each under $(OUT) with the guess, both plans, diff.json
# and diff.md; the tables are printed.
PIPELINE_CASES := case_fg case_b bw180
pipeline: build
	@mkdir -p $(OUT)
	@for c in $(PIPELINE_CASES); do \
		$(SLEW) diff fixtures/cases/$$c.json --seed 1 --out-dir $(OUT)/$$c || exit $$?; \
		echo; \
	done

fmt:
	$(CARGO) fmt --all

clippy:
	$(CARGO) clippy --workspace --all-targets --release -- -D warnings

clean:
	$(CARGO) clean
	rm -rf $(OUT)
