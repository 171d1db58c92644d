//! Ray-scene intersection behind one interface, with two interchangeable backends:
//! Intel Embree ([`embree`]) and the pure-Rust obvhs BVH ([`bvh`]).
//!
//! Both return the same preliminary [`Hit`] (Mitsuba 3's `PreliminaryIntersection`); surface
//! details are computed from it by backend-neutral code in [`crate::geometry`], so images
//! differ between backends only where a hit differs.

pub mod bvh;
pub mod embree;

use thiserror::Error;

use crate::geometry::Geometry;
// The types of the trait's signature, defined in the leaf `geometry::ray`.
pub use crate::geometry::{Hit, Ray};

/// A built acceleration structure. Queries are thread-safe.
pub trait Accel: Send + Sync {
    /// The closest hit along `ray`, if any.
    fn intersect(&self, ray: &Ray) -> Option<Hit>;
    /// Whether anything blocks `ray` within `[t_min, t_max]`.
    fn occluded(&self, ray: &Ray) -> bool;
    /// Which backend this is.
    fn backend(&self) -> Backend;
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
pub fn build(backend: Backend, geometry: &Geometry) -> Result<Box<dyn Accel>, AccelError> {
    validate(geometry)?;
    Ok(match backend {
        Backend::Embree => Box::new(embree::EmbreeAccel::build(geometry)?),
        Backend::Bvh => Box::new(bvh::BvhAccel::build(geometry)?),
    })
}

/// Checks the invariants both backends rely on.
pub fn validate(geometry: &Geometry) -> Result<(), AccelError> {
    for (i, mesh) in geometry.meshes.iter().enumerate() {
        let Some(first) = mesh.positions.first() else {
            return Err(AccelError::InvalidGeometry(format!("mesh {i} has no time steps")));
        };
        if mesh.positions.iter().any(|s| s.len() != first.len()) {
            return Err(AccelError::InvalidGeometry(format!("mesh {i}: time steps differ in vertex count")));
        }
        if mesh.indices.iter().flatten().any(|&v| v as usize >= first.len()) {
            return Err(AccelError::InvalidGeometry(format!("mesh {i}: vertex index out of range")));
        }
        if mesh.positions.iter().flatten().any(|p| !p.is_finite()) {
            return Err(AccelError::InvalidGeometry(format!("mesh {i}: non-finite vertex position")));
        }
    }
    for (i, o) in geometry.objects.iter().enumerate() {
        if o.mesh as usize >= geometry.meshes.len() {
            return Err(AccelError::InvalidGeometry(format!("object {i} refers to a missing mesh")));
        }
        if !matches!(
            o.time_range.start.partial_cmp(&o.time_range.end),
            Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
        ) {
            return Err(AccelError::InvalidGeometry(format!("object {i}: time range start after end")));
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
