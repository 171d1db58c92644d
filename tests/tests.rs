//! Strata's integration tests, one binary (as ripgrep does): each module is one area.

#[macro_use]
mod macros;
mod util;

mod accel_agreement;
mod architecture;
mod camera;
mod cli;
mod emitters;
mod farm;
mod image_io;
mod light_reference;
mod light_selection;
mod light_transport;
mod material_reference;
mod materials;
mod monte_carlo;
mod motion;
mod output_safety;
mod production;
mod render;
mod scene_format;
mod scene_fuzz;
mod spheres;
