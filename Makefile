# The two commands of the README: `make render` and `make test`. Both install what is missing.
CARGO ?= cargo
OUT ?= out

.PHONY: deps build render test test-deb test-slurm fuzz test-embree4 lint bench clean

deps:
	scripts/install-deps

build: deps
	$(CARGO) build --release

# Renders the default scene (the Cornell box) to out/cornell-box.exr and out/cornell-box.png.
render: build
	mkdir -p $(OUT)
	./target/release/strata render scenes/cornell-box -o $(OUT)/cornell-box.exr -o $(OUT)/cornell-box.png

lint: deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --workspace --all-targets -- -D warnings

# The whole test suite of both packages (the library `strata` and the binary `strata-cli` in
# cli/): formatting, lints, unit and integration tests (release: the statistical tests take
# many samples), and the benchmarks' code compiled as tests.
test: lint
	$(CARGO) test --release --workspace --all-targets

# Build the Debian package, install it, render an installed scene, remove it (needs root/sudo).
test-deb: deps
	scripts/test-deb

# Run docs/render-farm.md's Slurm job scripts (docs/farm/) on a one-node Slurm cluster started
# for the test (installs slurm-wlm and munge when missing): splits, merges and faults.
test-slurm: build
	scripts/test-slurm

# Fuzz the scene parser and mesh loaders for a bounded time (FUZZ_SECONDS, default 30), and
# run every loader on special files and damaged copies of the shipped files (FUZZ_LOADER_CASES).
fuzz: deps
	scripts/fuzz

# Stretch CI pass: the same tests against Embree 4 (headers from Debian 13, library from PyPI).
test-embree4: deps
	scripts/test-embree4

bench: build
	./target/release/strata bench
	$(CARGO) bench --workspace

clean:
	$(CARGO) clean
	rm -rf $(OUT)
