//! The world: what a scene file describes — geometry, materials, lights, camera and shutter —
//! and nothing about how it is rendered (pbrt-v4 §1.3.3 splits `BasicScene` from the
//! integrator the same way). [`crate::render::RenderSettings`] holds the rest; the loader
//! ([`crate::scene`]) produces both.

use std::path::PathBuf;
use std::sync::Arc;

use crate::camera::Camera;
use crate::geometry::Geometry;
use crate::light::LightSet;
use crate::material::Material;

/// A loaded world: geometry for the backends, and everything shading needs.
#[derive(Clone, Debug)]
pub struct World {
    /// The file it came from.
    pub path: PathBuf,
    /// Shared with the obvhs backend, which traverses it (no copy).
    pub geometry: Arc<Geometry>,
    pub materials: Vec<Material>,
    /// Material of each object (index into `materials`).
    pub object_materials: Vec<u32>,
    /// The `name` of each object whose shape was given one, as `(object, name)` in object order
    /// (an unnamed object is `shapes[i]`: [`World::object_name`]); only the named ones, since
    /// most objects of a large scene have none.
    pub object_names: Vec<(u32, Box<str>)>,
    pub lights: LightSet,
    pub camera: Camera,
    /// Shutter open and close times.
    pub shutter: (f32, f32),
    /// Every file the scene loaded besides the scene file itself (meshes, textures,
    /// environment maps), in load order: what a render depends on (`strata:inputs`).
    pub files: Vec<std::path::PathBuf>,
}

impl World {
    /// The material of `object`.
    #[inline]
    pub fn material(&self, object: u32) -> &Material {
        &self.materials[self.object_materials[object as usize] as usize]
    }

    /// The name of `object`: its shape's `name`, or `shapes[i]` (object `i` is shape `i`).
    pub fn object_name(&self, object: u32) -> std::borrow::Cow<'_, str> {
        match self.object_names.binary_search_by_key(&object, |(o, _)| *o) {
            Ok(i) => std::borrow::Cow::Borrowed(&self.object_names[i].1),
            Err(_) => std::borrow::Cow::Owned(format!("shapes[{object}]")),
        }
    }

    /// The first object called `name` ([`World::object_name`]).
    pub fn object_named(&self, name: &str) -> Option<u32> {
        (0..self.object_materials.len() as u32).find(|&o| self.object_name(o) == name)
    }
}
