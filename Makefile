# slew: `make` builds, `make test` is the whole check CI runs, `make pipeline` plans the
# dissertation's cases, `make bench` measures.
CARGO ?= cargo
SLEW := target/release/slew
OUT ?= out
CASES := case_a case_b case_fg bw180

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

bench: build
	$(SLEW) bench --scenario fixtures/cases/case_b.json

# Stage one on the dissertation's cases and the Bilimoria-Wie slew; one guess file each.
pipeline: build
	@mkdir -p $(OUT)
	@for c in $(CASES); do \
		echo "== $$c"; \
		$(SLEW) pso fixtures/cases/$$c.json --seed 1 --out $(OUT)/$$c.guess.json || exit $$?; \
	done

fmt:
	$(CARGO) fmt --all

clippy:
	$(CARGO) clippy --workspace --all-targets --release -- -D warnings

clean:
	$(CARGO) clean
	rm -rf $(OUT)
