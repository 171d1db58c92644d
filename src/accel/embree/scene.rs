//! Embree scenes and their geometry: triangle meshes, sphere points, oriented disc points and round linear curves with time steps, instances with per-step
//! matrices or quaternion decompositions, time ranges; a [`Scene`] must be committed into a
//! [`CommittedScene`] before it can be traced (embree-rs's typestate; Embree API reference
//! "rtcNewScene", "RTC_GEOMETRY_TYPE_TRIANGLE", "RTC_GEOMETRY_TYPE_INSTANCE").
#![allow(unsafe_code)] // reason: this module wraps Embree's C API.

use std::sync::Arc;

use glam::{Affine3A, Vec3, Vec4};

use super::device::Device;
use super::sys;
use crate::accel::AccelError;
use crate::geometry::{Disks, MeshCoverage, MeshRef, QuatDecomposition, Segments, Spheres, TimeRange};

/// One owned reference to an Embree scene, released on drop (as rust-openssl owns each C object).
struct SceneHandle(sys::RTCScene);

impl Drop for SceneHandle {
    fn drop(&mut self) {
        // SAFETY: the handle is non-null (checked in `Scene::new`) and this is our one reference;
        // instances and the device keep their own.
        unsafe { sys::rtcReleaseScene(self.0) };
    }
}

/// One owned reference to an Embree geometry, released on drop, so every early return after
/// `rtcNewGeometry` releases it (a scene it was attached to keeps its own reference).
struct GeometryHandle(sys::RTCGeometry);

impl GeometryHandle {
    fn new(device: &Device, kind: sys::RTCGeometryType, what: &str) -> Result<Self, AccelError> {
        // SAFETY: the device is live for the call.
        let raw = unsafe { sys::rtcNewGeometry(device.raw(), kind) };
        let handle = (!raw.is_null()).then_some(GeometryHandle(raw));
        device.check(what)?;
        handle.ok_or_else(|| AccelError::Embree(format!("{what} returned NULL")))
    }
}

impl Drop for GeometryHandle {
    fn drop(&mut self) {
        // SAFETY: non-null (checked in `new`); this is our one reference.
        unsafe { sys::rtcReleaseGeometry(self.0) };
    }
}

/// Memory a scene's geometry reads in place (`rtcSetSharedGeometryBuffer`), owned by the scene
/// so that it lives as long as the scene: a [`CommittedScene`] releases its Embree scene (and
/// with it the geometry) before it drops these. Never mutated while shared: the `Arc`s are
/// shared with the `Geometry` they came from, and a `Vec` behind a shared `Arc` cannot change.
#[derive(Default)]
struct Shared {
    _vertices: Vec<Arc<Vec<Vec3>>>,
    _triangles: Vec<Arc<Vec<[u32; 3]>>>,
    /// What the alpha filter of each alpha-masked mesh reads through its geometry's user data
    /// pointer ([`alpha_filter`]); boxed, so the pointer stays put.
    #[allow(clippy::vec_box)]
    // reason: Embree holds a pointer into each box; a `Vec<MeshCoverage>` would move them as it grows.
    _coverage: Vec<Box<MeshCoverage>>,
}

/// The triangles of [`Scene::attach_shared_triangles`]: shared as they are, or copied.
pub enum SharedTriangles<'a> {
    /// Every triangle of this array, traced in place.
    Shared(&'a Arc<Vec<[u32; 3]>>),
    /// The first `count` of these triangles, copied into a buffer Embree owns.
    Copied { count: usize, triangles: &'a mut dyn Iterator<Item = [u32; 3]> },
}

/// A scene being built. Holds a reference to the device.
pub struct Scene<'d> {
    handle: SceneHandle,
    device: &'d Device,
    shared: Shared,
}

/// A committed scene: immutable and safe to trace from many threads.
pub struct CommittedScene {
    // Field order is drop order: the Embree scene before the memory it reads.
    handle: SceneHandle,
    _shared: Shared,
}

// SAFETY: Embree allows concurrent rtcIntersect1/rtcOccluded1 on a committed scene from any
// number of threads ("Scene Object": "traversal ... can be done from multiple threads").
unsafe impl Send for CommittedScene {}
// SAFETY: as above; a committed scene is never modified.
unsafe impl Sync for CommittedScene {}

impl<'d> Scene<'d> {
    /// A new, empty scene with robust traversal (no missed hits on shared edges).
    pub fn new(device: &'d Device) -> Result<Scene<'d>, AccelError> {
        // SAFETY: the device is live.
        let raw = unsafe { sys::rtcNewScene(device.raw()) };
        // Owned before any early return, so a failed scene is released.
        let handle = (!raw.is_null()).then_some(SceneHandle(raw));
        device.check("rtcNewScene")?;
        let handle = handle.ok_or_else(|| AccelError::Embree("rtcNewScene returned NULL".into()))?;
        // SAFETY: `handle.0` is a live scene.
        unsafe {
            sys::rtcSetSceneFlags(handle.0, sys::RTC_SCENE_FLAG_ROBUST);
            sys::rtcSetSceneBuildQuality(handle.0, sys::RTC_BUILD_QUALITY_MEDIUM);
        }
        device.check("rtcSetSceneFlags")?;
        Ok(Scene { handle, device, shared: Shared::default() })
    }

    /// Switches the scene to Embree's compact layout (`RTC_SCENE_FLAG_COMPACT`, robust as
    /// before): triangle leaves hold vertex indices into the geometry's vertex buffer
    /// (Triangle4i, ~20 B per triangle) instead of copies of the vertices (Triangle4v, ~44 B),
    /// at the cost of a gather per leaf. Must be called before [`Scene::commit`].
    pub fn set_compact(&mut self) -> Result<(), AccelError> {
        // SAFETY: `self.handle` is a live, uncommitted scene.
        unsafe {
            sys::rtcSetSceneFlags(self.handle.0, sys::RTC_SCENE_FLAG_ROBUST | sys::RTC_SCENE_FLAG_COMPACT)
        };
        self.device.check("rtcSetSceneFlags(compact)")
    }

    /// Attaches a triangle mesh (all its time steps) as geometry `id`, existing over `range`.
    pub fn attach_mesh(&mut self, id: u32, mesh: MeshRef<'_>, range: TimeRange) -> Result<(), AccelError> {
        let dev = self.device;
        let handle = GeometryHandle::new(dev, sys::RTC_GEOMETRY_TYPE_TRIANGLE, "rtcNewGeometry(triangle)")?;
        let geom = handle.0;
        let steps = mesh.steps().max(1);
        // Embree applies a time range only to motion-blur geometry: give a static mesh
        // with a partial range two identical steps so that it, too, exists only then.
        let slots = if steps == 1 && range != TimeRange::FULL { 2 } else { steps };
        // SAFETY: `geom` is a live triangle geometry.
        unsafe { sys::rtcSetGeometryTimeStepCount(geom, slots as u32) };
        for slot in 0..slots {
            let vertices = mesh.positions(slot.min(steps - 1)).iter().map(|p| p.to_array());
            let n = mesh.vertex_count();
            fill_new_buffer(
                dev,
                geom,
                (sys::RTC_BUFFER_TYPE_VERTEX, slot, sys::RTC_FORMAT_FLOAT3),
                n,
                vertices,
                "vertex buffer",
            )?;
        }
        fill_new_buffer(
            dev,
            geom,
            (sys::RTC_BUFFER_TYPE_INDEX, 0, sys::RTC_FORMAT_UINT3),
            mesh.len(),
            mesh.triangles(),
            "index buffer",
        )?;
        if let Some(coverage) = MeshCoverage::of(&mesh) {
            self.set_alpha_filter(geom, Box::new(coverage))?;
        }
        self.finish_geometry(&handle, id, range)
    }

    /// Gives an alpha-masked mesh's geometry `geom` the intersection and occlusion filter
    /// [`alpha_filter`] over `coverage`, which the scene keeps until Embree's scene is released.
    fn set_alpha_filter(
        &mut self,
        geom: sys::RTCGeometry,
        coverage: Box<MeshCoverage>,
    ) -> Result<(), AccelError> {
        let user: *const MeshCoverage = &*coverage;
        // SAFETY: `geom` is a live, uncommitted triangle geometry; `user` points into the box,
        // which this scene and then its committed scene own (dropped after Embree's scene is
        // released, and a box's contents never move), and is only read, by `alpha_filter`.
        unsafe {
            sys::rtcSetGeometryUserData(geom, user.cast_mut().cast());
            sys::rtcSetGeometryIntersectFilterFunction(geom, Some(alpha_filter));
            sys::rtcSetGeometryOccludedFilterFunction(geom, Some(alpha_filter));
        }
        self.shared._coverage.push(coverage);
        self.device.check("alpha filter")
    }

    /// Attaches a static triangle geometry `id` (one time step, the full time range) that reads
    /// the first `vertex_count` of `vertices` in place instead of copying them, and `triangles`
    /// (indexing those vertices) in place or copied. The scene keeps both `Arc`s until Embree's
    /// scene is released. `vertices` must hold at least one element past `vertex_count`:
    /// Embree reads a shared vertex buffer's last vertex with a 16-byte load (API reference,
    /// "rtcSetSharedGeometryBuffer"), 4 bytes past a 12-byte vertex.
    pub fn attach_shared_triangles(
        &mut self,
        id: u32,
        vertices: &Arc<Vec<Vec3>>,
        vertex_count: usize,
        triangles: SharedTriangles<'_>,
    ) -> Result<(), AccelError> {
        if vertices.len() <= vertex_count {
            return Err(AccelError::Embree("a shared vertex buffer needs a padding vertex".into()));
        }
        let dev = self.device;
        let handle = GeometryHandle::new(dev, sys::RTC_GEOMETRY_TYPE_TRIANGLE, "rtcNewGeometry(triangle)")?;
        let geom = handle.0;
        // SAFETY: `geom` is a live triangle geometry; `vertices` holds `vertex_count` float3
        // items of 12 bytes (`Vec3` is `repr(C)`, three `f32`, 4-byte aligned as Embree requires)
        // and one more, so the 16-byte read at the last one stays inside the allocation; the
        // `Arc` is kept by this scene and then its committed scene, which releases the Embree
        // scene before it, and nothing can change the `Vec` while the `Arc` is shared.
        unsafe {
            sys::rtcSetSharedGeometryBuffer(
                geom,
                sys::RTC_BUFFER_TYPE_VERTEX,
                0,
                sys::RTC_FORMAT_FLOAT3,
                vertices.as_ptr().cast(),
                0,
                12,
                vertex_count,
            )
        };
        dev.check("shared vertex buffer")?;
        self.shared._vertices.push(Arc::clone(vertices));
        match triangles {
            SharedTriangles::Shared(t) => {
                // SAFETY: as for the vertices: `t` holds `t.len()` uint3 items of 12 bytes
                // (`[u32; 3]`), kept alive and unchanged by this scene as long as Embree's.
                unsafe {
                    sys::rtcSetSharedGeometryBuffer(
                        geom,
                        sys::RTC_BUFFER_TYPE_INDEX,
                        0,
                        sys::RTC_FORMAT_UINT3,
                        t.as_ptr().cast(),
                        0,
                        12,
                        t.len(),
                    )
                };
                dev.check("shared index buffer")?;
                self.shared._triangles.push(Arc::clone(t));
            }
            SharedTriangles::Copied { count: n, triangles: t } => {
                fill_new_buffer(
                    dev,
                    geom,
                    (sys::RTC_BUFFER_TYPE_INDEX, 0, sys::RTC_FORMAT_UINT3),
                    n,
                    t,
                    "index buffer",
                )?;
            }
        }
        self.finish_geometry(&handle, id, TimeRange::FULL)
    }

    /// Attaches capsule segments (all their time steps) as a `RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE`
    /// geometry `id`, existing over `range`: one `RTC_FORMAT_FLOAT4` vertex buffer `(x, y, z, r)`
    /// per time step (interpolated linearly) and one `RTC_FORMAT_UINT` index buffer of segment
    /// start vertices `0, 2, 4, …`, so no two segments are neighbours and each keeps both end
    /// caps (Embree API reference, "RTC_GEOMETRY_TYPE_*_CURVE"; the same calls in Embree 3 and
    /// 4, no flags buffer).
    pub fn attach_segments(
        &mut self,
        id: u32,
        segments: &Segments,
        range: TimeRange,
    ) -> Result<(), AccelError> {
        let dev = self.device;
        let handle = GeometryHandle::new(
            dev,
            sys::RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE,
            "rtcNewGeometry(round linear curve)",
        )?;
        let geom = handle.0;
        self.set_float4_steps(geom, &segments.steps, range, "segment buffer")?;
        let n = segments.len();
        let starts = (0..n as u32).map(|i| 2 * i);
        fill_new_buffer(
            dev,
            geom,
            (sys::RTC_BUFFER_TYPE_INDEX, 0, sys::RTC_FORMAT_UINT),
            n,
            starts,
            "segment index buffer",
        )?;
        self.finish_geometry(&handle, id, range)
    }

    /// Writes one `RTC_FORMAT_FLOAT4` vertex buffer per time step of `geom` (two identical
    /// steps for a static shape with a partial time range, as for meshes); returns the number
    /// of time steps set.
    fn set_float4_steps(
        &self,
        geom: sys::RTCGeometry,
        steps: &[Vec<Vec4>],
        range: TimeRange,
        what: &str,
    ) -> Result<usize, AccelError> {
        let dev = self.device;
        let steps: Vec<&Vec<Vec4>> = if steps.len() == 1 && range != TimeRange::FULL {
            vec![&steps[0]; 2]
        } else {
            steps.iter().collect()
        };
        let count = steps.len();
        // SAFETY: `geom` is a live geometry of a type with vertex time steps.
        unsafe { sys::rtcSetGeometryTimeStepCount(geom, count as u32) };
        for (slot, points) in steps.into_iter().enumerate() {
            let (n, points) = (points.len(), points.iter().map(|p| p.to_array()));
            fill_new_buffer(
                dev,
                geom,
                (sys::RTC_BUFFER_TYPE_VERTEX, slot, sys::RTC_FORMAT_FLOAT4),
                n,
                points,
                what,
            )?;
        }
        Ok(count)
    }

    /// Attaches analytic spheres (all their time steps) as a `RTC_GEOMETRY_TYPE_SPHERE_POINT`
    /// geometry `id`, existing over `range`: one `RTC_FORMAT_FLOAT4` vertex buffer `(x, y, z, r)`
    /// per time step, which Embree interpolates linearly (Embree API reference,
    /// "RTC_GEOMETRY_TYPE_SPHERE_POINT"; the same calls in Embree 3.10+ and 4).
    pub fn attach_spheres(&mut self, id: u32, spheres: &Spheres, range: TimeRange) -> Result<(), AccelError> {
        let dev = self.device;
        let handle =
            GeometryHandle::new(dev, sys::RTC_GEOMETRY_TYPE_SPHERE_POINT, "rtcNewGeometry(sphere point)")?;
        let geom = handle.0;
        self.set_float4_steps(geom, &spheres.steps, range, "sphere buffer")?;
        self.finish_geometry(&handle, id, range)
    }

    /// Attaches analytic disks (all their time steps) as a `RTC_GEOMETRY_TYPE_ORIENTED_DISC_POINT`
    /// geometry `id`, existing over `range`: per time step one `RTC_FORMAT_FLOAT4` vertex buffer
    /// `(x, y, z, r)` and one `RTC_FORMAT_FLOAT3` normal buffer (`RTC_BUFFER_TYPE_NORMAL`, the
    /// same normals at every step), which Embree interpolates linearly (Embree API reference,
    /// "RTC_GEOMETRY_TYPE_ORIENTED_DISC_POINT"; the same calls in Embree 3.10+ and 4).
    pub fn attach_disks(&mut self, id: u32, disks: &Disks, range: TimeRange) -> Result<(), AccelError> {
        let dev = self.device;
        let handle = GeometryHandle::new(
            dev,
            sys::RTC_GEOMETRY_TYPE_ORIENTED_DISC_POINT,
            "rtcNewGeometry(oriented disc point)",
        )?;
        let geom = handle.0;
        let slots = self.set_float4_steps(geom, &disks.steps, range, "disc buffer")?;
        let n = disks.len();
        for slot in 0..slots {
            let normals = disks.normals.iter().map(|n| n.to_array());
            fill_new_buffer(
                dev,
                geom,
                (sys::RTC_BUFFER_TYPE_NORMAL, slot, sys::RTC_FORMAT_FLOAT3),
                n,
                normals,
                "disc normal buffer",
            )?;
        }
        self.finish_geometry(&handle, id, range)
    }

    /// Attaches an instance of `child` as geometry `id` with matrix keys spread over `range`.
    pub fn attach_instance_matrices(
        &mut self,
        id: u32,
        child: &CommittedScene,
        keys: &[Affine3A],
        range: TimeRange,
    ) -> Result<(), AccelError> {
        self.attach_instance(id, child, keys.len(), range, |geom, key, step| {
            let m = &keys[key];
            let cols: [f32; 12] = [
                m.matrix3.x_axis.x,
                m.matrix3.x_axis.y,
                m.matrix3.x_axis.z,
                m.matrix3.y_axis.x,
                m.matrix3.y_axis.y,
                m.matrix3.y_axis.z,
                m.matrix3.z_axis.x,
                m.matrix3.z_axis.y,
                m.matrix3.z_axis.z,
                m.translation.x,
                m.translation.y,
                m.translation.z,
            ];
            // SAFETY: `geom` is a live instance; `cols` is 12 floats, the size of
            // RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, and Embree copies it.
            unsafe {
                sys::rtcSetGeometryTransform(
                    geom,
                    step as u32,
                    sys::RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR,
                    cols.as_ptr().cast(),
                )
            };
        })
    }

    /// Attaches an instance of `child` as geometry `id` with quaternion-decomposition keys.
    pub fn attach_instance_quaternions(
        &mut self,
        id: u32,
        child: &CommittedScene,
        keys: &[QuatDecomposition],
        range: TimeRange,
    ) -> Result<(), AccelError> {
        self.attach_instance(id, child, keys.len(), range, |geom, key, step| {
            let k = &keys[key];
            let q = k.rotation.normalize();
            let qd = sys::RTCQuaternionDecomposition {
                scale_x: k.scale.x,
                scale_y: k.scale.y,
                scale_z: k.scale.z,
                skew_xy: k.skew.x,
                skew_xz: k.skew.y,
                skew_yz: k.skew.z,
                shift_x: k.shift.x,
                shift_y: k.shift.y,
                shift_z: k.shift.z,
                quaternion_r: q.w,
                quaternion_i: q.x,
                quaternion_j: q.y,
                quaternion_k: q.z,
                translation_x: k.translation.x,
                translation_y: k.translation.y,
                translation_z: k.translation.z,
            };
            // SAFETY: `geom` is a live instance; Embree copies the decomposition.
            unsafe { sys::rtcSetGeometryTransformQuaternion(geom, step as u32, &qd) };
        })
    }

    fn attach_instance(
        &mut self,
        id: u32,
        child: &CommittedScene,
        steps: usize,
        range: TimeRange,
        set_key: impl Fn(sys::RTCGeometry, usize, usize),
    ) -> Result<(), AccelError> {
        let dev = self.device;
        // As for meshes: a partial time range needs at least two (here identical) keys.
        let keys = if steps == 1 && range != TimeRange::FULL { 2 } else { steps };
        let handle = GeometryHandle::new(dev, sys::RTC_GEOMETRY_TYPE_INSTANCE, "rtcNewGeometry(instance)")?;
        let geom = handle.0;
        // SAFETY: `geom` is a live instance and `child` a committed scene (the instance takes
        // its own reference to it).
        unsafe {
            sys::rtcSetGeometryInstancedScene(geom, child.raw());
            sys::rtcSetGeometryTimeStepCount(geom, keys as u32);
        }
        for step in 0..keys {
            set_key(geom, step.min(steps - 1), step);
        }
        dev.check("instance transform")?;
        self.finish_geometry(&handle, id, range)
    }

    fn finish_geometry(
        &mut self,
        geom: &GeometryHandle,
        id: u32,
        range: TimeRange,
    ) -> Result<(), AccelError> {
        let geom = geom.0;
        // SAFETY: `geom` is live; `self.handle` is an uncommitted scene; ids are unique per scene
        // (the caller attaches each object once); `range` passed `TimeRange::new`'s checks
        // (inside [0, 1], start < end), which Embree asserts.
        unsafe {
            if range != TimeRange::FULL {
                sys::rtcSetGeometryTimeRange(geom, range.start, range.end);
            }
            sys::rtcCommitGeometry(geom);
            sys::rtcAttachGeometryByID(self.handle.0, geom, id);
        }
        self.device.check("attach geometry")
    }

    /// Builds the BVH; the scene can be traced from then on.
    pub fn commit(self) -> Result<CommittedScene, AccelError> {
        // SAFETY: `self.handle` is a live scene with committed geometry.
        unsafe { sys::rtcCommitScene(self.handle.0) };
        self.device.check("rtcCommitScene")?;
        Ok(CommittedScene { handle: self.handle, _shared: self.shared })
    }
}

/// The intersection and occlusion filter of an alpha-masked mesh (Embree API reference,
/// "rtcSetGeometryIntersectFilterFunction", the same in Embree 3 and 4): Embree calls it for
/// each candidate hit, with `N` lanes (1 for `rtcIntersect1`/`rtcOccluded1`, 4, 8 or 16 for
/// packets) of which those whose `valid` is non-zero hold one; a lane whose hit the mask has no
/// surface at ([`MeshCoverage::covers`]) is set invalid, and Embree goes on as if the triangle
/// were not there. The hit is Embree's structure of arrays `RTCHitN`: `Ng_x, Ng_y, Ng_z, u, v,
/// primID, …`, each `N` wide (`RTCHitN_u` and its siblings, inline functions bindgen skips).
/// Allocates nothing; a panic (none is possible on validated geometry) is caught, not unwound
/// into Embree.
unsafe extern "C" fn alpha_filter(args: *const sys::RTCFilterFunctionNArguments) {
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: Embree passes arguments valid for the call.
        let args = unsafe { &*args };
        // SAFETY: the user data of every geometry given this filter is a `MeshCoverage` its
        // scene keeps alive (`Scene::set_alpha_filter`), read-only here.
        let coverage = unsafe { &*(args.geometryUserPtr as *const MeshCoverage) };
        let n = args.N as usize;
        let hit = args.hit as *const f32;
        for i in 0..n {
            // SAFETY: `valid` has `N` entries.
            let valid = unsafe { args.valid.add(i) };
            // SAFETY: as above; Embree allows the filter to write `valid`.
            if unsafe { *valid } == 0 {
                continue;
            }
            // SAFETY: `hit` is an `RTCHitN` of `N` lanes: `u` at `3N + i`, `v` at `4N + i` (f32),
            // `primID` at `5N + i` (u32, the same size).
            let (u, v, prim) =
                unsafe { (*hit.add(3 * n + i), *hit.add(4 * n + i), *hit.add(5 * n + i).cast::<u32>()) };
            if !coverage.covers(prim, u, v) {
                // SAFETY: as above.
                unsafe { *valid = 0 };
            }
        }
    }));
}

/// Has Embree allocate buffer `(kind, slot, format)` of `geom` with `n` items of
/// `size_of::<T>()` bytes, and writes the first `n` of `items` into it: every geometry
/// buffer Strata does not share is filled this way. `T` is the item's layout (`[f32; 3]` for
/// float3, `[u32; 3]` for uint3, `u32`, `[f32; 4]`), which `format` must describe for Embree to
/// read the right values; the writes stay inside the buffer whatever `format` says.
fn fill_new_buffer<T: Copy>(
    dev: &Device,
    geom: sys::RTCGeometry,
    (kind, slot, format): (sys::RTCBufferType, usize, sys::RTCFormat),
    n: usize,
    items: impl Iterator<Item = T>,
    what: &str,
) -> Result<(), AccelError> {
    // SAFETY: `geom` is a live geometry; Embree allocates (with its required padding) a
    // buffer of `n` items of `size_of::<T>()` bytes that the geometry owns.
    let dst =
        unsafe { sys::rtcSetNewGeometryBuffer(geom, kind, slot as u32, format, std::mem::size_of::<T>(), n) }
            as *mut T;
    dev.check(what)?;
    if dst.is_null() && n > 0 {
        return Err(AccelError::Embree(format!("{what} allocation failed")));
    }
    for (i, item) in items.take(n).enumerate() {
        // SAFETY: `dst` has room for `n` items of `T` (Embree's buffers are 16-byte aligned);
        // `take(n)` keeps `i` below `n`.
        unsafe { dst.add(i).write(item) };
    }
    Ok(())
}

impl CommittedScene {
    /// The raw handle, for queries in this module.
    pub(super) fn raw(&self) -> sys::RTCScene {
        self.handle.0
    }

    /// The scene's bounding box.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut b = sys::RTCBounds::default();
        // SAFETY: the scene is committed; `b` is a valid out-parameter.
        unsafe { sys::rtcGetSceneBounds(self.handle.0, &mut b) };
        (Vec3::new(b.lower_x, b.lower_y, b.lower_z), Vec3::new(b.upper_x, b.upper_y, b.upper_z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::TriangleMesh;

    /// A geometry Embree refuses to create is an error naming the call, not a null handle used
    /// later (the handle type never holds NULL).
    #[test]
    fn failed_geometry_creation_is_an_error() {
        let device = Device::new().unwrap();
        let e =
            GeometryHandle::new(&device, 999, "rtcNewGeometry(bogus)").err().expect("bogus type accepted");
        assert!(
            e.to_string().contains("rtcNewGeometry(bogus): unknown error (invalid geometry type)"),
            "{e}"
        );
        // The error was consumed: the device is usable afterwards.
        assert!(GeometryHandle::new(&device, sys::RTC_GEOMETRY_TYPE_TRIANGLE, "triangle").is_ok());
    }

    /// A failure after the geometry exists (here: attaching two geometries with one id) returns
    /// an error and releases the geometry and the scene on the way out.
    #[test]
    fn failed_attach_is_an_error() {
        let device = Device::new().unwrap();
        let mesh = TriangleMesh {
            positions: vec![vec![Vec3::ZERO, Vec3::X, Vec3::Y]],
            normals: None,
            uvs: None,
            colors: None,
            tangents: None,
            alphas: None,
            alpha_mask: None,
            indices: vec![[0, 1, 2]],
        };
        let mut scene = Scene::new(&device).unwrap();
        scene.attach_mesh(7, mesh.view(), TimeRange::FULL).unwrap();
        let e = scene.attach_mesh(7, mesh.view(), TimeRange::FULL).expect_err("duplicate id accepted");
        assert!(e.to_string().contains("attach geometry: invalid operation (invalid geometry ID"), "{e}");
    }

    /// Errors are per thread: an error raised on one thread is not reported by another thread's
    /// `check` on the same (shared) device, and is still there for its own thread.
    #[test]
    fn errors_are_per_thread() {
        let device = Device::new().unwrap();
        let device = &device;
        std::thread::scope(|s| {
            let (raised_tx, raised_rx) = std::sync::mpsc::channel();
            let (checked_tx, checked_rx) = std::sync::mpsc::channel::<()>();
            let failing = s.spawn(move || {
                // SAFETY: the device is live; an invalid type makes Embree return NULL and
                // record an error, nothing else.
                let raw = unsafe { sys::rtcNewGeometry(device.raw(), 999) };
                assert!(raw.is_null());
                raised_tx.send(()).unwrap();
                checked_rx.recv().unwrap();
                device.check("bogus")
            });
            raised_rx.recv().unwrap();
            assert!(device.check("other thread").is_ok(), "saw the other thread's error");
            checked_tx.send(()).unwrap();
            let own = failing.join().unwrap();
            let e = own.expect_err("the failing thread lost its error");
            assert!(e.to_string().contains("bogus: unknown error (invalid geometry type)"), "{e}");
        });
    }
}
