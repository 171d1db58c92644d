//! The Embree backend: safe wrappers over the system's Embree 3 or 4 (bindgen bindings in
//! [`sys`]), and [`EmbreeAccel`], which builds a two-level Embree scene from a
//! [`Geometry`]. This folder holds all of the crate's Embree `unsafe`.
//!
//! World-space objects are triangle (or, for analytic spheres, `RTC_GEOMETRY_TYPE_SPHERE_POINT`;
//! for analytic disks, `RTC_GEOMETRY_TYPE_ORIENTED_DISC_POINT`;
//! for capsule segments, `RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE`) geometries of the top scene; instanced objects are instance
//! geometries of the top scene pointing at one child scene per (shape, time range). Each
//! geometry is attached with its object index as its id, so `Hit::geom_id` is the object index
//! on both backends; small static world-space meshes share one geometry (a geometry costs Embree
//! about 700 bytes of its own), whose hits are mapped back to their object and primitive. Motion follows [`crate::geometry::motion`]: time steps for deformation,
//! matrix or quaternion keys for instances, `rtcSetGeometryTimeRange` for partial existence.
//! An alpha-masked mesh (`geometry::alpha`) is its own geometry (never merged: masked meshes are
//! not pooled) with an intersection and an occlusion filter function that drops the hits the
//! mask has no surface at, for single rays and packets alike; no other geometry has a filter.

pub mod bare;
mod device;
mod query;
mod scene;
pub mod sys;

use std::collections::HashMap;

pub use device::{enable_flush_to_zero, Device};
pub use scene::{CommittedScene, Scene, SharedTriangles};

use super::{Accel, AccelError, Backend, Hit, Ray};
use crate::geometry::{Geometry, InstanceMotion, Placement, Shape, TimeRange};

/// A top scene whose merged small meshes have at least this many triangles is built in Embree's
/// compact layout ([`Scene::set_compact`]): it saves ~35 B per triangle of the whole top scene
/// (~70 B per quad object), and pays where there are many small objects; an ordinary scene (the
/// Cornell box: 36 merged triangles) keeps the faster layout.
const COMPACT_MIN_MERGED_TRIANGLES: usize = 1 << 15;

/// A committed two-level Embree scene.
pub struct EmbreeAccel {
    // Field order is drop order: scenes before the device.
    top: CommittedScene,
    /// The id of the geometry of merged small meshes, and the (object, primitive) of each of
    /// its triangles, so that hits name the object and its own primitive as on every backend.
    merged: Option<(u32, Vec<(u32, u32)>)>,
    _children: Vec<CommittedScene>,
    _device: Device,
    /// The packet width batches are traced in: [`packet_width`].
    width: usize,
}

/// The packet width for this CPU and library: the ISA's vector width in rays (AVX-512 → 16,
/// AVX/AVX2 → 8, else 4), capped by the widest packet the library supports natively.
pub fn packet_width(device: &Device) -> usize {
    let isa = match cpu_isa() {
        "avx512" => 16,
        "avx2" | "avx" => 8,
        _ => 4,
    };
    isa.min(device.native_packet_width().max(4) as usize)
}

impl EmbreeAccel {
    /// The committed top-level scene (for the bare loop of [`bare`]).
    pub(crate) fn top(&self) -> &CommittedScene {
        &self.top
    }

    /// Builds the Embree scene for `geometry` on a new default device.
    pub fn build(geometry: &Geometry) -> Result<Self, AccelError> {
        Self::build_with(Device::new()?, geometry)
    }

    /// Builds the Embree scene for `geometry` on `device`.
    /// Validates `geometry` first ([`super::validate`]): out-of-range indices, time ranges outside
    /// `[0, 1]` and the like never reach Embree.
    pub fn build_with(device: Device, geometry: &Geometry) -> Result<Self, AccelError> {
        super::validate(geometry)?;
        let mut children: Vec<CommittedScene> = Vec::new();
        let mut child_of: HashMap<(Shape, u32, u32), usize> = HashMap::new();
        let mut top = Scene::new(&device)?;
        // Attaches `shape` as geometry `id` of `scene`, existing over `range`.
        let attach = |scene: &mut Scene, id: u32, shape: Shape, range: TimeRange| match shape {
            Shape::Mesh(m) => scene.attach_mesh(id, geometry.meshes.get(m), range),
            Shape::Spheres(s) => scene.attach_spheres(id, &geometry.spheres[s as usize], range),
            Shape::Segments(s) => scene.attach_segments(id, &geometry.segments[s as usize], range),
            Shape::Disks(s) => scene.attach_disks(id, &geometry.disks[s as usize], range),
        };
        // Pooled meshes (static, at most `POOL_MAX_TRIANGLES` triangles: quads, boxes, small
        // tessellations) of world-space objects existing at all times are merged, in object order,
        // into one geometry that reads the pool's vertices in place: a geometry costs Embree about
        // 700 bytes of its own, more than such a mesh's triangles.
        let pooled = |object: &crate::geometry::Object| match (object.shape, &object.placement) {
            (Shape::Mesh(m), Placement::World) if object.time_range == TimeRange::FULL => {
                geometry.meshes.pooled_triangles(m)
            }
            _ => None,
        };
        // Sized exactly (not grown by doubling): it is alive while Embree builds.
        let merged_triangles: usize = geometry.objects.iter().filter_map(pooled).map(|r| r.len()).sum();
        let mut merged_prims = Vec::with_capacity(merged_triangles);
        // Whether the merged triangles are the whole pool in order (each pooled mesh used by one
        // such object, as the loader makes them), so Embree can read the pool's triangles too.
        let mut next_pool_triangle = Some(0);
        // The merged geometry takes the id of its first object, which has no geometry of its own:
        // Embree sizes its per-geometry tables by the largest id attached, so an id past every
        // object (as before) cost ~65 bytes per object in a scene of only small meshes.
        let mut merged_id = None;
        for (id, object) in geometry.objects.iter().enumerate() {
            let id = id as u32;
            if geometry.shape_len(object.shape) == 0 {
                continue;
            }
            let range = object.time_range;
            match &object.placement {
                Placement::World => match pooled(object) {
                    Some(triangles) => {
                        merged_id.get_or_insert(id);
                        next_pool_triangle =
                            next_pool_triangle.filter(|&n| n == triangles.start).map(|_| triangles.end);
                        merged_prims.extend((0..triangles.len() as u32).map(|p| (id, p)));
                    }
                    None => attach(&mut top, id, object.shape, range)?,
                },
                Placement::Instance(motion) => {
                    let key = (object.shape, range.start.to_bits(), range.end.to_bits());
                    let child = match child_of.get(&key) {
                        Some(&c) => c,
                        None => {
                            let mut scene = Scene::new(&device)?;
                            attach(&mut scene, 0, object.shape, range)?;
                            children.push(scene.commit()?);
                            child_of.insert(key, children.len() - 1);
                            children.len() - 1
                        }
                    };
                    let child = &children[child];
                    match &**motion {
                        InstanceMotion::Static(m) => {
                            top.attach_instance_matrices(id, child, std::slice::from_ref(m), range)?
                        }
                        InstanceMotion::Matrices(keys) => {
                            top.attach_instance_matrices(id, child, keys, range)?
                        }
                        InstanceMotion::Quaternions(keys) => {
                            top.attach_instance_quaternions(id, child, keys, range)?
                        }
                    }
                }
            }
        }
        let merged = match merged_id {
            None => None,
            Some(id) => {
                let pool = geometry.meshes.pool();
                let all = pool.indices();
                let mut copied = geometry.objects.iter().filter_map(pooled).flat_map(|r| &all[r]).copied();
                let triangles = if next_pool_triangle == Some(all.len()) {
                    SharedTriangles::Shared(all)
                } else {
                    SharedTriangles::Copied { count: merged_triangles, triangles: &mut copied }
                };
                top.attach_shared_triangles(id, pool.padded_positions(), pool.positions().len(), triangles)?;
                if merged_triangles >= COMPACT_MIN_MERGED_TRIANGLES {
                    top.set_compact()?;
                }
                Some((id, merged_prims))
            }
        };
        let top = top.commit()?;
        let width = packet_width(&device);
        Ok(EmbreeAccel { top, merged, _children: children, _device: device, width })
    }
}

impl EmbreeAccel {
    /// A hit on the geometry of merged small meshes, renamed to its object and own primitive.
    #[inline]
    fn unmerge(&self, hit: &mut Hit) {
        if let Some((id, prims)) = &self.merged {
            if hit.geom_id == *id {
                (hit.geom_id, hit.prim_id) = prims[hit.prim_id as usize];
            }
        }
    }
}

impl Accel for EmbreeAccel {
    #[inline]
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if !super::traceable_time(ray.time) {
            return None;
        }
        let mut hit = query::intersect1(&self.top, ray)?;
        self.unmerge(&mut hit);
        Some(hit)
    }

    #[inline]
    fn occluded(&self, ray: &Ray) -> bool {
        super::traceable_time(ray.time) && query::occluded1(&self.top, ray)
    }

    fn backend(&self) -> Backend {
        Backend::Embree
    }

    fn batch_width(&self) -> usize {
        self.width
    }

    /// Packets of [`Accel::batch_width`] rays (`rtcIntersect4/8/16`); a shorter last chunk
    /// is a packet with its tail lanes masked off.
    fn intersect_batch(&self, rays: &[Ray], valid: &[bool], hits: &mut [Option<Hit>]) {
        assert!(rays.len() == valid.len() && rays.len() == hits.len(), "batch slices differ in length");
        let w = self.width;
        for ((r, v), h) in rays.chunks(w).zip(valid.chunks(w)).zip(hits.chunks_mut(w)) {
            match w {
                16 => query::packet16::intersect(&self.top, r, v, h),
                8 => query::packet8::intersect(&self.top, r, v, h),
                _ => query::packet4::intersect(&self.top, r, v, h),
            }
        }
        if self.merged.is_some() {
            hits.iter_mut().flatten().for_each(|hit| self.unmerge(hit));
        }
    }

    /// Packets of [`Accel::batch_width`] rays (`rtcOccluded4/8/16`).
    fn occluded_batch(&self, rays: &[Ray], valid: &[bool], occluded: &mut [bool]) {
        assert!(rays.len() == valid.len() && rays.len() == occluded.len(), "batch slices differ in length");
        let w = self.width;
        for ((r, v), o) in rays.chunks(w).zip(valid.chunks(w)).zip(occluded.chunks_mut(w)) {
            match w {
                16 => query::packet16::occluded(&self.top, r, v, o),
                8 => query::packet8::occluded(&self.top, r, v, o),
                _ => query::packet4::occluded(&self.top, r, v, o),
            }
        }
    }
}

/// What `strata info` reports about Embree.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EmbreeInfo {
    /// The library's version (from the device).
    pub library_version: String,
    /// The headers' version Strata was built against.
    pub header_version: String,
    /// Embree 3 or 4 API.
    pub api: u32,
    /// The widest native packet the library supports (4 = SSE, 8 = AVX/AVX2, 16 = AVX-512).
    pub native_packet_width: u32,
    /// The best ISA this CPU offers among those Embree has kernels for.
    pub isa: &'static str,
}

/// Embree's version and ISA, for `strata info`.
pub fn info() -> Result<EmbreeInfo, AccelError> {
    let device = Device::new()?;
    Ok(EmbreeInfo {
        library_version: device.version(),
        header_version: env!("STRATA_EMBREE_HEADER_VERSION").to_string(),
        api: if cfg!(embree4) { 4 } else { 3 },
        native_packet_width: device.native_packet_width(),
        isa: cpu_isa(),
    })
}

/// The ISA Embree dispatches to on this CPU: the best of its kernel sets the CPU supports.
fn cpu_isa() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512dq")
        {
            return "avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            return "avx2";
        }
        if std::arch::is_x86_feature_detected!("avx") {
            return "avx";
        }
        if std::arch::is_x86_feature_detected!("sse4.2") {
            return "sse4.2";
        }
        "sse2"
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        "neon"
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::geometry::{Object, TimeRange, TriangleMesh};

    fn quad_at(z: f32) -> Vec<Vec3> {
        vec![
            Vec3::new(-1.0, -1.0, z),
            Vec3::new(1.0, -1.0, z),
            Vec3::new(1.0, 1.0, z),
            Vec3::new(-1.0, 1.0, z),
        ]
    }

    fn scene(steps: Vec<Vec<Vec3>>, range: TimeRange) -> EmbreeAccel {
        let mesh = TriangleMesh {
            positions: steps,
            normals: None,
            uvs: None,
            colors: None,
            tangents: None,
            alphas: None,
            alpha_mask: None,
            indices: vec![[0, 1, 2], [0, 2, 3]],
        };
        let geometry = Geometry {
            meshes: vec![mesh].into(),
            objects: vec![Object::mesh(0, Placement::World, range)],
            ..Default::default()
        };
        EmbreeAccel::build(&geometry).unwrap()
    }

    #[test]
    fn hits_a_quad_at_the_right_distance() {
        let accel = scene(vec![quad_at(-2.0)], TimeRange::FULL);
        let hit =
            accel.intersect(&Ray::new(Vec3::new(0.5, 0.25, 0.0), Vec3::new(0.0, 0.0, -1.0), 0.0)).unwrap();
        assert!((hit.t - 2.0).abs() < 1e-5);
        assert_eq!(hit.geom_id, 0);
        assert!(accel.intersect(&Ray::new(Vec3::new(1.5, 0.0, 0.0), Vec3::NEG_Z, 0.0)).is_none());
        assert!(accel.occluded(&Ray::new(Vec3::ZERO, Vec3::NEG_Z, 0.0)));
        let short = Ray { t_max: 1.5, ..Ray::new(Vec3::ZERO, Vec3::NEG_Z, 0.0) };
        assert!(!accel.occluded(&short));
    }

    /// The public constructor validates: bad input returns an error instead of reaching Embree.
    #[test]
    fn build_validates_its_input() {
        let mesh = |indices| TriangleMesh {
            positions: vec![quad_at(-2.0)],
            normals: None,
            uvs: None,
            colors: None,
            tangents: None,
            alphas: None,
            alpha_mask: None,
            indices,
        };
        let geometry = |mesh, time_range| Geometry {
            meshes: vec![mesh].into(),
            objects: vec![Object::mesh(0, Placement::World, time_range)],
            ..Default::default()
        };
        let bad_index = geometry(mesh(vec![[0, 1, 2], [0, 2, 4]]), TimeRange::FULL);
        let e = EmbreeAccel::build(&bad_index).err().expect("out-of-range index accepted");
        assert!(e.to_string().contains("vertex index out of range"), "{e}");
        for (start, end) in [(1.0, 2.0), (-1.0, 0.0), (0.5, 0.5), (0.0, f32::NAN)] {
            let g = geometry(mesh(vec![[0, 1, 2]]), TimeRange { start, end });
            let e = EmbreeAccel::build(&g).err().expect("bad time range accepted");
            assert!(e.to_string().contains("time range"), "{e}");
        }
    }

    /// Rays at times outside the frame miss (Embree would assert on them).
    #[test]
    fn rays_outside_the_frame_miss() {
        let accel = scene(vec![quad_at(-2.0)], TimeRange::FULL);
        for time in [-0.5, 1.5, f32::NAN] {
            assert!(accel.intersect(&Ray::new(Vec3::ZERO, Vec3::NEG_Z, time)).is_none());
            assert!(!accel.occluded(&Ray::new(Vec3::ZERO, Vec3::NEG_Z, time)));
        }
    }

    #[test]
    fn time_range_semantics() {
        let r = TimeRange { start: 0.25, end: 0.75 };
        let accel = scene(vec![quad_at(-2.0), quad_at(-4.0)], r);
        let ray = |t| Ray::new(Vec3::ZERO, Vec3::NEG_Z, t);
        assert!(accel.intersect(&ray(0.1)).is_none());
        assert!(accel.intersect(&ray(0.8)).is_none());
        let h = accel.intersect(&ray(0.5)).unwrap();
        assert!((h.t - 3.0).abs() < 1e-4, "t = {}", h.t);
        // Which quad is hit, not the last bit of t: Embree's AVX2 and AVX-512 kernels round
        // the distance differently (1.9999999 vs 2.0).
        let at_start = accel.intersect(&ray(0.25)).map(|h| h.t);
        let at_end = accel.intersect(&ray(0.75)).map(|h| h.t);
        assert!(at_start.is_some_and(|t| (t - 2.0).abs() < 1e-5), "the range is [start, end): {at_start:?}");
        assert_eq!(at_end, None, "the range is [start, end)");
        // A static mesh with a range, and the default range at t = 1.
        let s = scene(vec![quad_at(-2.0)], r);
        assert!(s.intersect(&ray(0.1)).is_none() && s.intersect(&ray(0.8)).is_none());
        assert!(s.intersect(&ray(0.5)).is_some());
        let full = scene(vec![quad_at(-2.0), quad_at(-4.0)], TimeRange::FULL);
        let at_one = full.intersect(&ray(1.0)).map(|h| h.t);
        assert!(at_one.is_some_and(|t| (t - 4.0).abs() < 1e-5), "the full range is closed at 1: {at_one:?}");
    }
}
