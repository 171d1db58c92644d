//! Ray-scene intersection behind one interface, with two interchangeable backends:
//! Intel Embree ([`embree`]) and the pure-Rust obvhs BVH ([`bvh`]).
//!
//! Both return the same preliminary [`Hit`] (Mitsuba 3's `PreliminaryIntersection`); surface
//! details are computed from it by backend-neutral code in [`crate::geometry`], so images
//! differ between backends only where a hit differs.

pub mod bvh;
pub mod embree;

use std::sync::Arc;

use thiserror::Error;

use crate::geometry::{Geometry, Shape};
// The types of the trait's signature, defined in the leaf `geometry::ray`.
pub use crate::geometry::{Hit, Ray};

/// Whether a ray time lies in the frame `[0, 1]`, the only times either backend traces (Embree
/// asserts it); rays at other times (or NaN) miss everything on both backends.
#[inline]
pub(crate) fn traceable_time(time: f32) -> bool {
    (0.0..=1.0).contains(&time)
}

/// The widest batch any backend traces in one call (Embree's AVX-512 packets of 16); batch
/// callers size their lane pools with [`Accel::batch_width`], which is at most this.
pub const MAX_BATCH: usize = 16;

/// A built acceleration structure. Queries are thread-safe.
///
/// Ray times outside the frame `[0, 1]` (which the loader's shutter check rules out) miss.
///
/// The batch queries answer several rays at once, each lane exactly as the single-ray query
/// would, with a per-lane `valid` mask: lanes whose `valid` is false are not traced and get
/// `None` / `false`. All three slices have the same length (any length; backends split it into
/// their packets). The default implementations loop over the single-ray queries.
pub trait Accel: Send + Sync {
    /// The closest hit along `ray`, if any.
    fn intersect(&self, ray: &Ray) -> Option<Hit>;
    /// Whether anything blocks `ray` within `[t_min, t_max]`.
    fn occluded(&self, ray: &Ray) -> bool;
    /// Which backend this is.
    fn backend(&self) -> Backend;

    /// The batch size this backend traces best (Embree: its packet width on this CPU, 4, 8
    /// or 16; at most [`MAX_BATCH`]).
    fn batch_width(&self) -> usize {
        8
    }

    /// `hits[i] = intersect(&rays[i])` for every lane with `valid[i]`, `None` elsewhere.
    fn intersect_batch(&self, rays: &[Ray], valid: &[bool], hits: &mut [Option<Hit>]) {
        assert!(rays.len() == valid.len() && rays.len() == hits.len(), "batch slices differ in length");
        for ((ray, &v), hit) in rays.iter().zip(valid).zip(hits.iter_mut()) {
            *hit = if v { self.intersect(ray) } else { None };
        }
    }

    /// `occluded[i] = occluded(&rays[i])` for every lane with `valid[i]`, `false` elsewhere.
    fn occluded_batch(&self, rays: &[Ray], valid: &[bool], occluded: &mut [bool]) {
        assert!(rays.len() == valid.len() && rays.len() == occluded.len(), "batch slices differ in length");
        for ((ray, &v), o) in rays.iter().zip(valid).zip(occluded.iter_mut()) {
            *o = v && self.occluded(ray);
        }
    }
}

/// The ray-tracing backend, chosen at run time (`--accel embree|bvh`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Intel Embree (the system's Embree 3 or 4).
    #[default]
    Embree,
    /// The pure-Rust obvhs compressed wide BVH.
    Bvh,
}

impl Backend {
    /// Both backends.
    pub const ALL: [Backend; 2] = [Backend::Embree, Backend::Bvh];
}

/// A backend name that is neither `embree` nor `bvh`.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("unknown backend '{0}' (known: embree, bvh)")]
pub struct UnknownBackend(pub String);

impl std::str::FromStr for Backend {
    type Err = UnknownBackend;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Backend::ALL.into_iter().find(|b| b.to_string() == s).ok_or_else(|| UnknownBackend(s.into()))
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Backend::Embree => "embree",
            Backend::Bvh => "bvh",
        })
    }
}

/// Errors building an acceleration structure.
#[derive(Debug, Error)]
pub enum AccelError {
    #[error("Embree: {0}")]
    Embree(String),
    #[error("invalid geometry: {0}")]
    InvalidGeometry(String),
}

/// Builds the acceleration structure for `geometry` with `backend`.
///
/// Each backend's constructor validates `geometry` (with [`validate`]) itself, so no caller can
/// skip the check.
/// The obvhs backend traverses its own copy of `geometry`; [`build_shared`] shares it instead.
pub fn build(backend: Backend, geometry: &Geometry) -> Result<Box<dyn Accel>, AccelError> {
    Ok(match backend {
        Backend::Embree => Box::new(embree::EmbreeAccel::build(geometry)?),
        Backend::Bvh => Box::new(bvh::BvhAccel::build(geometry)?),
    })
}

/// [`build`] for geometry the caller shares: the obvhs backend keeps a reference to it, not a
/// copy (Embree copies what it needs into its own buffers either way).
pub fn build_shared(backend: Backend, geometry: &Arc<Geometry>) -> Result<Box<dyn Accel>, AccelError> {
    Ok(match backend {
        Backend::Embree => Box::new(embree::EmbreeAccel::build(geometry)?),
        Backend::Bvh => Box::new(bvh::BvhAccel::build_shared(geometry)?),
    })
}

/// The shortest time between neighbouring time steps either backend accepts. Embree's
/// motion-blur builders assert (segments of 3·10⁻⁸) or hang (8·10⁻⁹) on shorter ones; 10⁻⁶ is 13×
/// the shortest that was seen to work (7.8·10⁻⁸, 129 keys over 10⁻⁵).
pub const MIN_TIME_SEGMENT: f32 = 1.0e-6;

/// Checks the invariants both backends rely on: every index in range, finite vertices, finite
/// sphere and disk centres with positive finite radii, unit disk normals, time
/// steps of one size, invertible instance keys, and time ranges inside the frame `[0, 1]` with
/// `start < end` ([`crate::geometry::TimeRange::new`]) and time steps at least
/// [`MIN_TIME_SEGMENT`] apart. Called by each backend's constructor,
/// once; nothing that fails it reaches Embree.
pub(crate) fn validate(geometry: &Geometry) -> Result<(), AccelError> {
    for (i, mesh) in geometry.meshes.iter().enumerate() {
        if mesh.steps() == 0 {
            return Err(AccelError::InvalidGeometry(format!("mesh {i} has no time steps")));
        }
        let first = mesh.positions(0);
        if mesh.position_steps().any(|s| s.len() != first.len()) {
            return Err(AccelError::InvalidGeometry(format!("mesh {i}: time steps differ in vertex count")));
        }
        if mesh.triangles().flatten().any(|v| v as usize >= first.len()) {
            return Err(AccelError::InvalidGeometry(format!("mesh {i}: vertex index out of range")));
        }
        if mesh.position_steps().flatten().any(|p| !p.is_finite()) {
            return Err(AccelError::InvalidGeometry(format!("mesh {i}: non-finite vertex position")));
        }
        if mesh.alpha_mask().is_some() {
            // The alpha test indexes these per vertex (and runs inside Embree's callbacks).
            let n = first.len();
            let texels = |t: &crate::geometry::AlphaTexture| t.width as usize * t.height as usize;
            let bad_texture = mesh
                .alpha_mask()
                .and_then(|m| m.texture.as_ref())
                .is_some_and(|t| t.alpha.len() != texels(t));
            if bad_texture
                || mesh.uvs().is_some_and(|t| t.len() != n)
                || mesh.alphas().is_some_and(|a| a.len() != n)
            {
                return Err(AccelError::InvalidGeometry(format!(
                    "mesh {i}: an alpha mask whose texture is not width × height texels, or texture \
                     coordinates or vertex alphas not one per vertex"
                )));
            }
        }
    }
    for (i, spheres) in geometry.spheres.iter().enumerate() {
        let Some(first) = spheres.steps.first() else {
            return Err(AccelError::InvalidGeometry(format!("sphere set {i} has no time steps")));
        };
        if spheres.steps.iter().any(|s| s.len() != first.len()) {
            return Err(AccelError::InvalidGeometry(format!(
                "sphere set {i}: time steps differ in sphere count"
            )));
        }
        if spheres.steps.iter().flatten().any(|s| !(s.is_finite() && s.w > 0.0)) {
            return Err(AccelError::InvalidGeometry(format!(
                "sphere set {i}: non-finite centre or radius, or a radius that is not positive"
            )));
        }
    }
    for (i, segments) in geometry.segments.iter().enumerate() {
        let Some(first) = segments.steps.first() else {
            return Err(AccelError::InvalidGeometry(format!("segment set {i} has no time steps")));
        };
        if first.len() % 2 != 0 || segments.steps.iter().any(|s| s.len() != first.len()) {
            return Err(AccelError::InvalidGeometry(format!(
                "segment set {i}: time steps differ in vertex count, or an odd number of ends"
            )));
        }
        for step in &segments.steps {
            for e in step.chunks_exact(2) {
                let (a, b) = (e[0], e[1]);
                if !(a.is_finite() && b.is_finite() && a.w > 0.0 && a.w == b.w) {
                    return Err(AccelError::InvalidGeometry(format!(
                        "segment set {i}: non-finite end, or radii that are not positive and equal"
                    )));
                }
                if a.truncate() == b.truncate() {
                    return Err(AccelError::InvalidGeometry(format!(
                        "segment set {i}: a segment of zero length"
                    )));
                }
            }
        }
    }
    for (i, disks) in geometry.disks.iter().enumerate() {
        let Some(first) = disks.steps.first() else {
            return Err(AccelError::InvalidGeometry(format!("disk set {i} has no time steps")));
        };
        if disks.steps.iter().any(|s| s.len() != first.len()) || disks.normals.len() != first.len() {
            return Err(AccelError::InvalidGeometry(format!(
                "disk set {i}: time steps or normals differ in disk count"
            )));
        }
        if disks.steps.iter().flatten().any(|s| !(s.is_finite() && s.w > 0.0)) {
            return Err(AccelError::InvalidGeometry(format!(
                "disk set {i}: non-finite centre or radius, or a radius that is not positive"
            )));
        }
        if disks.normals.iter().any(|n| !(n.is_finite() && (n.length() - 1.0).abs() <= 1e-4)) {
            return Err(AccelError::InvalidGeometry(format!(
                "disk set {i}: a normal that is not a unit vector"
            )));
        }
    }
    for (i, o) in geometry.objects.iter().enumerate() {
        let missing = match o.shape {
            Shape::Mesh(m) => m as usize >= geometry.meshes.len(),
            Shape::Spheres(s) => s as usize >= geometry.spheres.len(),
            Shape::Segments(s) => s as usize >= geometry.segments.len(),
            Shape::Disks(s) => s as usize >= geometry.disks.len(),
        };
        if missing {
            return Err(AccelError::InvalidGeometry(format!(
                "object {i} refers to a missing mesh, sphere, segment or disk set"
            )));
        }
        if let Err(e) = o.time_range.check() {
            return Err(AccelError::InvalidGeometry(format!("object {i}: time range {e}")));
        }
        let steps = match &o.placement {
            crate::geometry::Placement::Instance(m) => m.steps(),
            crate::geometry::Placement::World => 1,
        }
        .max(geometry.shape_steps(o.shape));
        let segment = (o.time_range.end - o.time_range.start) / steps.saturating_sub(1).max(1) as f32;
        if segment < MIN_TIME_SEGMENT {
            return Err(AccelError::InvalidGeometry(format!(
                "object {i}: time range [{}, {}) is too short for its {steps} time steps \
                 (each step must span at least {MIN_TIME_SEGMENT:e} of the frame)",
                o.time_range.start, o.time_range.end
            )));
        }
        if let crate::geometry::Placement::Instance(m) = &o.placement {
            if m.steps() == 0 {
                return Err(AccelError::InvalidGeometry(format!("object {i}: instance without keys")));
            }
            for k in 0..m.steps() {
                let x = m.key(k);
                let det = x.matrix3.determinant();
                if !(x.is_finite()
                    && det.is_finite()
                    && det.abs() >= crate::geometry::MIN_INVERTIBLE_DETERMINANT)
                {
                    return Err(AccelError::InvalidGeometry(format!(
                        "object {i}: instance key {k} is not finite or not invertible"
                    )));
                }
            }
        }
    }
    Ok(())
}
