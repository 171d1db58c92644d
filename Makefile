# The two commands of the README: `make render` and `make test`. Both install what is missing.
CARGO ?= cargo
OUT ?= out

.PHONY: deps build render test test-deb test-slurm fuzz test-embree4 lint bench bench-peers clean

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
	$(CARGO) clippy --release --all-targets -- -D warnings

# The whole test suite: formatting, lints, unit and integration tests (release: the
# statistical tests take many samples), and the benchmarks' code compiled as tests.
test: lint
	$(CARGO) test --release --all-targets

# Build the Debian package, install it, render an installed scene, remove it (needs root/sudo).
test-deb: deps
	scripts/test-deb

# Run docs/render-farm.md's Slurm job scripts (docs/farm/) on a one-node Slurm cluster started
# for the test (installs slurm-wlm and munge when missing): splits, merges and faults.
test-slurm: build
	scripts/test-slurm

# Fuzz the scene parser and mesh loaders for a bounded time (FUZZ_SECONDS, default 30).
fuzz: deps
	scripts/fuzz

# Stretch CI pass: the same tests against Embree 4 (headers from Debian 13, library from PyPI).
test-embree4: deps
	scripts/test-embree4

bench: build
	./target/release/strata bench
	$(CARGO) bench

# Strata vs Mitsuba 3.9.1 (llvm_ad_rgb): seconds to RMSE 0.0029 on the Cornell box and a heavy
# scene, with peak RSS (docs/benchmarks.md). Installs libllvm19 and a venv; BENCH_SMOKE=1: tiny.
bench-peers: deps
	scripts/bench-peers

clean:
	$(CARGO) clean
	rm -rf $(OUT)
