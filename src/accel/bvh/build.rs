//! The CWBVH builds of the obvhs backend: one BLAS per mesh over its triangles' boxes, one
//! per sphere set over its spheres' boxes, one per segment set over its capsules' boxes and one per disk set over its disks' boxes (unions over all time steps), one TLAS over the
//! objects' boxes (over their whole motion).

use std::sync::Arc;
use std::time::Duration;

use obvhs::{aabb::Aabb, cwbvh::builder::build_cwbvh, cwbvh::CwBvh, BvhBuildParams};
use rayon::prelude::*;

use super::{BvhAccel, ToObject};
use crate::accel::AccelError;
use crate::geometry::{Disks, Geometry, InstanceMotion, MeshRef, Placement, Segments, Shape, Spheres};

/// The obvhs build preset for both levels: `very_fast_build` (PLOC search radius 1, 1 %
/// reinsertion, up to 3 triangles per leaf). The higher-quality presets built slower and traced
/// no faster on million-triangle meshes (ARCHITECTURE.md, "Benchmarks"; `strata bench` measures
/// the backends). Debug builds also run obvhs's validation: about 4 s for 1.3M triangles.
pub const BUILD_PARAMS: BvhBuildParams = BvhBuildParams::very_fast_build();

impl BvhAccel {
    /// Builds the two-level BVH for a copy of `geometry` with [`BUILD_PARAMS`] (tests; a
    /// render shares the world's geometry: [`BvhAccel::build_shared`]).
    pub fn build(geometry: &Geometry) -> Result<Self, AccelError> {
        Self::build_with(&Arc::new(geometry.clone()), BUILD_PARAMS)
    }

    /// Builds the two-level BVH for `geometry`, which it keeps a reference to, not a copy.
    pub fn build_shared(geometry: &Arc<Geometry>) -> Result<Self, AccelError> {
        Self::build_with(geometry, BUILD_PARAMS)
    }

    /// Builds the two-level BVH with the given obvhs preset.
    pub fn build_with(geometry: &Arc<Geometry>, params: BvhBuildParams) -> Result<Self, AccelError> {
        crate::accel::validate(geometry)?;

        // BLAS for every non-empty mesh some object uses, in parallel over meshes.
        let mut used = vec![false; geometry.meshes.len()];
        let mut used_spheres = vec![false; geometry.spheres.len()];
        let mut used_segments = vec![false; geometry.segments.len()];
        let mut used_disks = vec![false; geometry.disks.len()];
        for o in &geometry.objects {
            match o.shape {
                Shape::Mesh(m) => used[m as usize] = true,
                Shape::Spheres(s) => used_spheres[s as usize] = true,
                Shape::Segments(s) => used_segments[s as usize] = true,
                Shape::Disks(s) => used_disks[s as usize] = true,
            }
        }
        let blas: Vec<Option<CwBvh>> = (0..geometry.meshes.len() as u32)
            .into_par_iter()
            .zip(used.par_iter())
            .map(|(m, &used)| {
                let mesh = geometry.meshes.get(m);
                (used && !mesh.is_empty()).then(|| build_blas(mesh, params))
            })
            .collect();
        let sphere_blas: Vec<Option<CwBvh>> = geometry
            .spheres
            .iter()
            .zip(&used_spheres)
            .map(|(s, &used)| (used && !s.is_empty()).then(|| build_sphere_blas(s, params)))
            .collect();
        let segment_blas: Vec<Option<CwBvh>> = geometry
            .segments
            .iter()
            .zip(&used_segments)
            .map(|(s, &used)| (used && !s.is_empty()).then(|| build_segment_blas(s, params)))
            .collect();
        let disk_blas: Vec<Option<CwBvh>> = geometry
            .disks
            .iter()
            .zip(&used_disks)
            .map(|(s, &used)| (used && !s.is_empty()).then(|| build_disk_blas(s, params)))
            .collect();

        // TLAS over the objects that have primitives.
        let mut boxes = Vec::with_capacity(geometry.objects.len());
        let mut objects = Vec::with_capacity(geometry.objects.len());
        for (i, o) in geometry.objects.iter().enumerate() {
            let built = match o.shape {
                Shape::Mesh(m) => blas[m as usize].is_some(),
                Shape::Spheres(s) => sphere_blas[s as usize].is_some(),
                Shape::Segments(s) => segment_blas[s as usize].is_some(),
                Shape::Disks(s) => disk_blas[s as usize].is_some(),
            };
            if !built {
                continue;
            }
            let (lo, hi) = geometry.object_bounds(i as u32);
            let b = Aabb::new(lo.into(), hi.into());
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
                Placement::Instance(motion) => match &**motion {
                    InstanceMotion::Static(m) => ToObject::Static(m.inverse()),
                    InstanceMotion::Matrices(_) | InstanceMotion::Quaternions(_) => ToObject::Moving,
                },
            })
            .collect();

        Ok(BvhAccel {
            geometry: Arc::clone(geometry),
            blas,
            sphere_blas,
            segment_blas,
            disk_blas,
            tlas,
            tlas_objects,
            to_object,
        })
    }
}

/// Builds one mesh's BLAS over its triangles' boxes, each the union over all time steps.
fn build_blas(mesh: MeshRef<'_>, params: BvhBuildParams) -> CwBvh {
    let boxes: Vec<Aabb> = mesh
        .triangles()
        .map(|idx| {
            let mut b = Aabb::INVALID;
            for step in mesh.position_steps() {
                for i in idx {
                    b.extend(step[i as usize].into());
                }
            }
            b
        })
        .collect();
    build_cwbvh(&boxes, params, &mut Duration::default())
}

/// Builds one sphere set's BLAS over its spheres' boxes, each the union over all time steps.
fn build_sphere_blas(spheres: &Spheres, params: BvhBuildParams) -> CwBvh {
    let boxes: Vec<Aabb> = (0..spheres.len() as u32)
        .map(|i| {
            let (lo, hi) = spheres.sphere_bounds(i);
            Aabb::new(lo.into(), hi.into())
        })
        .collect();
    build_cwbvh(&boxes, params, &mut Duration::default())
}

/// Builds one segment set's BLAS over its capsules' boxes, each the union over all time steps.
fn build_segment_blas(segments: &Segments, params: BvhBuildParams) -> CwBvh {
    let boxes: Vec<Aabb> = (0..segments.len() as u32)
        .map(|i| {
            let (lo, hi) = segments.segment_bounds(i);
            Aabb::new(lo.into(), hi.into())
        })
        .collect();
    build_cwbvh(&boxes, params, &mut Duration::default())
}

/// Builds one disk set's BLAS over its disks' boxes, each the union over all time steps.
fn build_disk_blas(disks: &Disks, params: BvhBuildParams) -> CwBvh {
    let boxes: Vec<Aabb> = (0..disks.len() as u32)
        .map(|i| {
            let (lo, hi) = disks.disk_bounds(i);
            Aabb::new(lo.into(), hi.into())
        })
        .collect();
    build_cwbvh(&boxes, params, &mut Duration::default())
}
