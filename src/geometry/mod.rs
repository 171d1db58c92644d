//! Backend-neutral scene geometry: meshes, how objects are placed and move, and the surface
//! details computed from a backend's preliminary hit (pbrt-v4 §6.1, "Shapes"; §3.9.8 for motion).
//!
//! Both ray-tracing backends are built from a [`Geometry`] and return the same
//! [`Hit`] ([`ray`], shared with `crate::accel`); everything after the hit is computed here, once.

pub mod frame;
pub mod interaction;
pub mod mesh;
pub mod motion;
pub mod ray;
pub mod shapes;

use glam::{Affine3A, Vec3};

pub use frame::Frame;
pub use interaction::{offset_origin, SurfaceInteraction};
pub use mesh::TriangleMesh;
pub use motion::{InstanceMotion, QuatDecomposition, TimeRange};
pub use ray::{Hit, Ray};

/// The smallest `|det|` of a transform's linear part that counts as invertible, for the
/// loader's static transforms and the backends' instance keys alike (a uniform scale of
/// 10⁻⁴ is `det = 10⁻¹²`: anything smaller loses the geometry to f32 rounding).
pub const MIN_INVERTIBLE_DETERMINANT: f32 = 1e-12;

/// Index of a mesh in [`Geometry::meshes`].
pub type MeshId = u32;

/// How an object's mesh is placed in the world.
#[derive(Clone, Debug, PartialEq)]
pub enum Placement {
    /// The mesh is already in world space (its own time steps may still deform it).
    World,
    /// The mesh is instanced with a (possibly moving) object-to-world transform.
    Instance(InstanceMotion),
}

/// One traceable object: a mesh, its placement, and when it exists.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    pub mesh: MeshId,
    pub placement: Placement,
    /// When the object exists; its mesh's time steps and its instance keys are spread over it.
    pub time_range: TimeRange,
}

/// All geometry of a scene. `Hit::geom_id` indexes `objects`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Geometry {
    pub meshes: Vec<TriangleMesh>,
    pub objects: Vec<Object>,
}

impl Geometry {
    /// The object-to-world transform of `object` at `time` (identity for world-space meshes).
    #[inline]
    pub fn object_to_world(&self, object: u32, time: f32) -> Affine3A {
        let o = &self.objects[object as usize];
        match &o.placement {
            Placement::World => Affine3A::IDENTITY,
            Placement::Instance(m) => m.at(&o.time_range, time),
        }
    }

    /// The world-space vertices of triangle `prim` of `object` at `time`.
    #[inline]
    pub fn world_triangle(&self, object: u32, prim: u32, time: f32) -> [Vec3; 3] {
        let o = &self.objects[object as usize];
        let tri = self.meshes[o.mesh as usize].triangle_at(prim, &o.time_range, time);
        match &o.placement {
            Placement::World => tri,
            Placement::Instance(m) => {
                let x = m.at(&o.time_range, time);
                tri.map(|p| x.transform_point3(p))
            }
        }
    }

    /// Total triangle count over all objects (instances count their mesh each time).
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| self.meshes[o.mesh as usize].len()).sum()
    }
}
