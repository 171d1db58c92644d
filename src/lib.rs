//! Strata: a Monte Carlo renderer built around the view of rendering as integration.
//!
//! See `ARCHITECTURE.md` for the module map and data flow.
#![deny(unsafe_code)]

pub mod accel;
pub mod cli;
pub mod geometry;
pub mod sampling;
pub mod stats;
