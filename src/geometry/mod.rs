//! Backend-neutral scene geometry: meshes, analytic spheres and disks, capsule segments, how objects are placed and move, and the surface
//! details computed from a backend's preliminary hit (pbrt-v4 §6.1, "Shapes"; §3.9.8 for motion).
//!
//! Both ray-tracing backends are built from a [`Geometry`] and return the same
//! [`Hit`] ([`ray`], shared with `crate::accel`); everything after the hit is computed here, once.

pub mod alpha;
pub mod disk;
pub mod frame;
pub mod interaction;
pub mod mesh;
pub mod motion;
pub mod ray;
pub mod segment;
pub mod shapes;
pub mod sphere;
pub mod texel;

use glam::{Affine3A, Vec3};

pub use alpha::{AlphaMask, AlphaTexture, MeshCoverage};
pub use disk::{Disks, DisksId};
pub use frame::Frame;
pub use interaction::{offset_origin, SurfaceInteraction};
pub use mesh::{MeshPool, MeshRef, Meshes, TriangleMesh, POOL_MAX_TRIANGLES};
pub use motion::{InstanceMotion, QuatDecomposition, TimeRange};
pub use ray::{Hit, Ray};
pub use segment::{Segments, SegmentsId};
pub use sphere::{Spheres, SpheresId};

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
    /// The mesh is instanced with a (possibly moving) object-to-world transform. (Boxed: most
    /// objects of a large scene are in world space, and inline it would make every `Object`
    /// 24 bytes larger.)
    Instance(Box<InstanceMotion>),
}

/// What an object traces: one of the geometry's triangle meshes, sphere, segment or disk sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Shape {
    /// `Geometry::meshes[id]`.
    Mesh(MeshId),
    /// `Geometry::spheres[id]` (analytic spheres, [`sphere`]).
    Spheres(SpheresId),
    /// `Geometry::segments[id]` (capsule segments, [`segment`]).
    Segments(SegmentsId),
    /// `Geometry::disks[id]` (analytic disks, [`disk`]).
    Disks(DisksId),
}

/// One traceable object: a mesh or a set of spheres, its placement, and when it exists.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    pub shape: Shape,
    pub placement: Placement,
    /// When the object exists; its shape's time steps and its instance keys are spread over it.
    pub time_range: TimeRange,
}

impl Object {
    /// An object tracing mesh `mesh`.
    pub fn mesh(mesh: MeshId, placement: Placement, time_range: TimeRange) -> Object {
        Object { shape: Shape::Mesh(mesh), placement, time_range }
    }

    /// An object tracing sphere set `spheres`.
    pub fn spheres(spheres: SpheresId, placement: Placement, time_range: TimeRange) -> Object {
        Object { shape: Shape::Spheres(spheres), placement, time_range }
    }

    /// An object tracing disk set `disks`.
    pub fn disks(disks: DisksId, placement: Placement, time_range: TimeRange) -> Object {
        Object { shape: Shape::Disks(disks), placement, time_range }
    }

    /// An object tracing segment set `segments`.
    pub fn segments(segments: SegmentsId, placement: Placement, time_range: TimeRange) -> Object {
        Object { shape: Shape::Segments(segments), placement, time_range }
    }

    /// The mesh it traces, if it is a mesh.
    #[inline]
    pub fn mesh_id(&self) -> Option<MeshId> {
        match self.shape {
            Shape::Mesh(m) => Some(m),
            Shape::Spheres(_) | Shape::Segments(_) | Shape::Disks(_) => None,
        }
    }
}

/// All geometry of a scene. `Hit::geom_id` indexes `objects`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Geometry {
    /// Triangle meshes (objects refer to them with [`Shape::Mesh`]; [`Meshes::get`]).
    pub meshes: Meshes,
    /// Analytic sphere sets (objects refer to them with [`Shape::Spheres`]).
    pub spheres: Vec<Spheres>,
    /// Capsule segment sets (objects refer to them with [`Shape::Segments`]).
    pub segments: Vec<Segments>,
    /// Analytic disk sets (objects refer to them with [`Shape::Disks`]).
    pub disks: Vec<Disks>,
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

    /// The world-space vertices of triangle `prim` of `object` at `time`. `object` must be a
    /// mesh object (a sphere object has no triangles: this panics).
    #[inline]
    pub fn world_triangle(&self, object: u32, prim: u32, time: f32) -> [Vec3; 3] {
        let o = &self.objects[object as usize];
        let Shape::Mesh(mesh) = o.shape else { panic!("object {object} is not a triangle mesh") };
        Self::placed_triangle(o, &self.meshes.get(mesh), prim, time)
    }

    /// [`Geometry::world_triangle`] for a caller that already holds the object's mesh.
    #[inline]
    fn placed_triangle(o: &Object, mesh: &MeshRef, prim: u32, time: f32) -> [Vec3; 3] {
        let tri = mesh.triangle_at(prim, &o.time_range, time);
        match &o.placement {
            Placement::World => tri,
            Placement::Instance(m) => {
                let x = m.at(&o.time_range, time);
                tri.map(|p| x.transform_point3(p))
            }
        }
    }

    /// The world-space centre and radius of sphere `prim` of sphere object `object` at
    /// `time`, for placements that keep it a sphere (world space, or an instance that is a
    /// similarity at `time`: the radius is scaled by the transform's first column length).
    /// `None` for mesh objects.
    #[inline]
    pub fn world_sphere(&self, object: u32, prim: u32, time: f32) -> Option<(Vec3, f32)> {
        let o = &self.objects[object as usize];
        let Shape::Spheres(set) = o.shape else { return None };
        let (c, r) = self.spheres[set as usize].sphere_at(prim, &o.time_range, time);
        Some(match &o.placement {
            Placement::World => (c, r),
            Placement::Instance(m) => {
                let x = m.at(&o.time_range, time);
                (x.transform_point3(c), r * x.matrix3.x_axis.length())
            }
        })
    }

    /// The world-space ends and radius of segment `prim` of segment object `object` at
    /// `time`, for placements that keep it a capsule (as [`Geometry::world_sphere`]). `None`
    /// for other objects.
    #[inline]
    pub fn world_segment(&self, object: u32, prim: u32, time: f32) -> Option<(Vec3, Vec3, f32)> {
        let o = &self.objects[object as usize];
        let Shape::Segments(set) = o.shape else { return None };
        let (a, b, r) = self.segments[set as usize].segment_at(prim, &o.time_range, time);
        Some(match &o.placement {
            Placement::World => (a, b, r),
            Placement::Instance(m) => {
                let x = m.at(&o.time_range, time);
                (x.transform_point3(a), x.transform_point3(b), r * x.matrix3.x_axis.length())
            }
        })
    }

    /// The world-space centre, unit normal and radius of disk `prim` of disk object `object`
    /// at `time`, for placements that keep it a disk (as [`Geometry::world_sphere`]: the normal
    /// by the inverse transpose). `None` for other objects.
    #[inline]
    pub fn world_disk(&self, object: u32, prim: u32, time: f32) -> Option<(Vec3, Vec3, f32)> {
        let o = &self.objects[object as usize];
        let Shape::Disks(set) = o.shape else { return None };
        let (c, n, r) = self.disks[set as usize].disk_at(prim, &o.time_range, time);
        Some(match &o.placement {
            Placement::World => (c, n, r),
            Placement::Instance(m) => {
                let x = m.at(&o.time_range, time);
                let n = (x.matrix3.inverse().transpose() * n).normalize_or_zero();
                (x.transform_point3(c), n, r * x.matrix3.x_axis.length())
            }
        })
    }

    /// Number of time steps of `shape`.
    pub fn shape_steps(&self, shape: Shape) -> usize {
        match shape {
            Shape::Mesh(m) => self.meshes.get(m).steps(),
            Shape::Spheres(s) => self.spheres[s as usize].steps(),
            Shape::Segments(s) => self.segments[s as usize].steps(),
            Shape::Disks(s) => self.disks[s as usize].steps(),
        }
    }

    /// Number of primitives (triangles or spheres) of `shape`.
    pub fn shape_len(&self, shape: Shape) -> usize {
        match shape {
            Shape::Mesh(m) => self.meshes.get(m).len(),
            Shape::Spheres(s) => self.spheres[s as usize].len(),
            Shape::Segments(s) => self.segments[s as usize].len(),
            Shape::Disks(s) => self.disks[s as usize].len(),
        }
    }

    /// Object-space box of `shape` over all its time steps.
    pub fn shape_bounds(&self, shape: Shape) -> (Vec3, Vec3) {
        match shape {
            Shape::Mesh(m) => self.meshes.get(m).bounds(),
            Shape::Spheres(s) => self.spheres[s as usize].bounds(),
            Shape::Segments(s) => self.segments[s as usize].bounds(),
            Shape::Disks(s) => self.disks[s as usize].bounds(),
        }
    }

    /// World box of `object` over its whole motion (conservative for moving instances).
    pub fn object_bounds(&self, object: u32) -> (Vec3, Vec3) {
        let o = &self.objects[object as usize];
        let (lo, hi) = self.shape_bounds(o.shape);
        match &o.placement {
            Placement::World => (lo, hi),
            Placement::Instance(m) => m.world_bounds(lo, hi),
        }
    }

    /// Total triangle count over all objects (instances count their mesh each time).
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().filter_map(|o| o.mesh_id()).map(|m| self.meshes.get(m).len()).sum()
    }

    /// Total analytic sphere count over all objects.
    pub fn sphere_count(&self) -> usize {
        self.objects
            .iter()
            .filter_map(|o| match o.shape {
                Shape::Spheres(s) => Some(self.spheres[s as usize].len()),
                Shape::Mesh(_) | Shape::Segments(_) | Shape::Disks(_) => None,
            })
            .sum()
    }

    /// Total capsule segment count over all objects.
    pub fn segment_count(&self) -> usize {
        self.objects
            .iter()
            .filter_map(|o| match o.shape {
                Shape::Segments(s) => Some(self.segments[s as usize].len()),
                Shape::Mesh(_) | Shape::Spheres(_) | Shape::Disks(_) => None,
            })
            .sum()
    }

    /// Total analytic disk count over all objects.
    pub fn disk_count(&self) -> usize {
        self.objects
            .iter()
            .filter_map(|o| match o.shape {
                Shape::Disks(s) => Some(self.disks[s as usize].len()),
                Shape::Mesh(_) | Shape::Spheres(_) | Shape::Segments(_) => None,
            })
            .sum()
    }
}
