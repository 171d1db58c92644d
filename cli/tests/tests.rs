//! The `strata` binary's integration tests, one binary like the library's (`tests/tests.rs`):
//! each module runs target/…/strata (`CARGO_BIN_EXE_strata`), which only this package has.

// One set of helpers for both packages: the library's, included rather than copied.
#[path = "../../tests/util.rs"]
mod util;

mod cli;
mod farm;
mod loader_fuzz;
mod memory;
mod output_safety;
mod production;
mod scene_format;
