//! Raw bindings that bindgen generates from the system's Embree headers (`build.rs`).
#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals, dead_code)] // reason: C names, as generated.
#![allow(unsafe_code, clippy::all, clippy::undocumented_unsafe_blocks)] // reason: generated FFI declarations and layout tests.

include!(concat!(env!("OUT_DIR"), "/embree_sys.rs"));

/// `RTC_INVALID_GEOMETRY_ID`, a macro bindgen does not translate.
pub const RTC_INVALID_GEOMETRY_ID: u32 = u32::MAX;
