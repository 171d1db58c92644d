//! The CWBVH builds of the obvhs backend: one BLAS per mesh over its triangles' boxes (unions
//! over all time steps), one TLAS over the objects' boxes (over their whole motion).

use std::time::Duration;

use obvhs::{aabb::Aabb, cwbvh::builder::build_cwbvh, cwbvh::CwBvh, BvhBuildParams};
use rayon::prelude::*;

use super::{BvhAccel, ToObject};
use crate::accel::AccelError;
use crate::geometry::{Geometry, InstanceMotion, Object, Placement, TriangleMesh};

/// The obvhs build preset for both levels: `very_fast_build` (PLOC search radius 1, 1 %
/// reinsertion, up to 3 triangles per leaf). The higher-quality presets built slower and traced
/// no faster on million-triangle meshes (ARCHITECTURE.md, "Benchmarks"; `strata bench` measures
/// the backends). Debug builds also run obvhs's validation: about 4 s for 1.3M triangles.
pub const BUILD_PARAMS: BvhBuildParams = BvhBuildParams::very_fast_build();

impl BvhAccel {
    /// Builds the two-level BVH for `geometry` with [`BUILD_PARAMS`].
    pub fn build(geometry: &Geometry) -> Result<Self, AccelError> {
        Self::build_with(geometry, BUILD_PARAMS)
    }

    /// Builds the two-level BVH with the given obvhs preset.
    pub fn build_with(geometry: &Geometry, params: BvhBuildParams) -> Result<Self, AccelError> {
        crate::accel::validate(geometry)?;

        // BLAS for every non-empty mesh some object uses, in parallel over meshes.
        let mut used = vec![false; geometry.meshes.len()];
        for o in &geometry.objects {
            used[o.mesh as usize] = true;
        }
        let blas: Vec<Option<CwBvh>> = geometry
            .meshes
            .par_iter()
            .zip(used.par_iter())
            .map(|(mesh, &used)| (used && !mesh.is_empty()).then(|| build_blas(mesh, params)))
            .collect();

        // TLAS over the objects that have triangles.
        let mut boxes = Vec::with_capacity(geometry.objects.len());
        let mut objects = Vec::with_capacity(geometry.objects.len());
        for (i, o) in geometry.objects.iter().enumerate() {
            if blas[o.mesh as usize].is_none() {
                continue;
            }
            let b = object_bounds(o, &geometry.meshes[o.mesh as usize]);
            if !(b.min.is_finite() && b.max.is_finite()) {
                return Err(AccelError::InvalidGeometry(format!(
                    "object {i}: non-finite bounds (bad instance transform?)"
                )));
            }
            boxes.push(b);
            objects.push(i as u32);
        }
        let tlas = if boxes.is_empty() {
            CwBvh::default()
        } else {
            build_cwbvh(&boxes, params, &mut Duration::default())
        };
        // Resolve the TLAS's primitive order once, so traversal maps a slot straight to an object.
        let tlas_objects = tlas.primitive_indices.iter().map(|&p| objects[p as usize]).collect();

        let to_object = geometry
            .objects
            .iter()
            .map(|o| match &o.placement {
                Placement::World => ToObject::Identity,
                Placement::Instance(InstanceMotion::Static(m)) => ToObject::Static(m.inverse()),
                Placement::Instance(_) => ToObject::Moving,
            })
            .collect();

        Ok(BvhAccel { geometry: geometry.clone(), blas, tlas, tlas_objects, to_object })
    }
}

/// Builds one mesh's BLAS over its triangles' boxes, each the union over all time steps.
fn build_blas(mesh: &TriangleMesh, params: BvhBuildParams) -> CwBvh {
    let boxes: Vec<Aabb> = mesh
        .indices
        .iter()
        .map(|idx| {
            let mut b = Aabb::INVALID;
            for step in &mesh.positions {
                for &i in idx {
                    b.extend(step[i as usize].into());
                }
            }
            b
        })
        .collect();
    build_cwbvh(&boxes, params, &mut Duration::default())
}

/// An object's world box over its whole motion.
fn object_bounds(object: &Object, mesh: &TriangleMesh) -> Aabb {
    let (lo, hi) = mesh.bounds();
    let (lo, hi) = match &object.placement {
        Placement::World => (lo, hi),
        Placement::Instance(m) => m.world_bounds(lo, hi),
    };
    Aabb::new(lo.into(), hi.into())
}
