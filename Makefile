# The two commands of the README: `make render` and `make test`. Both install what is missing.
CARGO ?= cargo
# With no cargo/rustc >= Cargo.toml's rust-version on the PATH, scripts/install-deps installs
# Debian's cargo-web/rustc-web into /usr/bin, so /usr/bin goes first (a new enough rustup
# toolchain on the PATH is kept as it is).
export PATH := $(shell scripts/install-deps --path)
OUT ?= out

.PHONY: deps build render test tests test-deb test-debian13 test-slurm fuzz lint bench bench-peers blender-fixtures clean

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
test: lint tests

# The tests alone (scripts/test-debian13 runs these inside Debian 13: fmt and clippy are
# checked once, here, with the PATH's toolchain).
tests: deps
	$(CARGO) test --release --workspace --all-targets

# The Debian source package built with dpkg-buildpackage on this machine (Debian 12 or 13) by
# Debian's Rust, lintian-clean, installed, every shipped scene rendered, removed (root/sudo).
test-deb: deps
	scripts/test-deb

# The whole test suite and the Debian package in a Debian 13 chroot: Debian's Rust, Embree 4.3.3,
# OpenImageIO 2.5 (root/sudo; the chroot is cached in /var/cache/strata).
test-debian13: deps
	scripts/test-debian13

# Run docs/render-farm.md's Slurm job scripts (docs/farm/) on a one-node Slurm cluster started
# for the test (installs slurm-wlm and munge when missing): splits, merges and faults.
test-slurm: build
	scripts/test-slurm

# Fuzz the scene parser and mesh loaders for a bounded time (FUZZ_SECONDS, default 30), and
# run every loader on special files and damaged copies of the shipped files (FUZZ_LOADER_CASES).
fuzz: deps
	scripts/fuzz

bench: build
	./target/release/strata bench
	$(CARGO) bench --workspace

# Strata vs Mitsuba 3.9.1 (llvm_ad_rgb): seconds to RMSE 0.0029 on the Cornell box and a heavy
# scene, with peak RSS (docs/benchmarks.md). Installs libllvm19 and a venv; BENCH_SMOKE=1: tiny.
bench-peers: deps
	scripts/bench-peers

# Regenerates tests/data/blender/ (scene.glb, truth.json, cycles-albedo.exr; docs/gltf.md,
# "Blender fixtures") with Blender 5.0.1's glTF exporter and Cycles, from the `bpy` wheel in a
# venv under target/ (362 MB; needs Python 3.11). Never run by the tests or CI: they read the
# committed outputs.
BPY_VENV ?= target/bpy-venv
blender-fixtures:
	test -x $(BPY_VENV)/bin/python || python3.11 -m venv $(BPY_VENV)
	$(BPY_VENV)/bin/python -c 'import bpy' 2>/dev/null || $(BPY_VENV)/bin/pip install bpy==5.0.1
	$(BPY_VENV)/bin/python scripts/blender_fixtures.py

clean:
	$(CARGO) clean
	rm -rf $(OUT)
