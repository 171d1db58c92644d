//! Strata's integration tests, one binary (as ripgrep does): each module is one area. The
//! tests that run the `strata` binary are the binary package's (`cli/tests/`).

#[macro_use]
mod macros;
mod util;

mod accel_agreement;
mod architecture;
mod camera;
mod disks;
mod emitters;
mod gltf;
mod gltf_alpha;
mod gltf_animation;
mod gltf_animation_select;
mod gltf_blender;
mod gltf_deform;
mod gltf_emission;
mod gltf_normal;
mod gltf_texcoords;
mod image_io;
mod light_reference;
mod light_selection;
mod light_transport;
mod line_lights;
mod material_pbr;
mod material_reference;
mod material_transmission;
mod materials;
mod monte_carlo;
mod motion;
mod packets;
mod ply;
mod render;
mod scene_fuzz;
mod spheres;
