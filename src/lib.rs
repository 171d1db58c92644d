//! Strata: a Monte Carlo renderer built around the view of rendering as integration.
//!
//! See `ARCHITECTURE.md` for the module map and data flow.
#![deny(unsafe_code)]
#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

pub mod accel;
pub mod camera;
pub mod compare;
pub mod context;
pub mod film;
pub mod fsutil;
pub mod geometry;
pub mod image_io;
pub mod integrator;
pub mod light;
pub mod material;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod stats;
pub mod world;
