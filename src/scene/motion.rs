//! Placement and motion of a shape: the static `transform` baked into its vertices and
//! normals, rigid `motion` keys (matrices, or quaternion decompositions resampled onto
//! uniform time steps), and deformation by constant vertex `velocity` (`docs/scene-format.md`,
//! "Motion"; the interpolation itself is in `geometry::motion`).

use glam::{Affine3A, Quat, Vec3};

use super::format::{Interpolation, MotionSpec, TransformSpec, VelocitySpec};
use super::{Builder, SceneError};
use crate::geometry::{InstanceMotion, Placement, QuatDecomposition, TimeRange, TriangleMesh};

impl Builder<'_> {
    /// Bakes the static transform `t` into the vertices (and normals) of `mesh`.
    pub(super) fn bake_transform(
        &self,
        mesh: &mut TriangleMesh,
        t: &TransformSpec,
        key: &str,
    ) -> Result<(), SceneError> {
        if t.time.is_some() {
            return Err(self.invalid(format!("{key}.transform.time"), "only motion keys have times"));
        }
        let x = self.transform(t, &format!("{key}.transform"))?;
        if x.matrix3.determinant().abs() < crate::geometry::MIN_INVERTIBLE_DETERMINANT {
            return Err(self.invalid(format!("{key}.transform"), "the transform is singular (a zero scale?)"));
        }
        let normal_matrix = x.matrix3.inverse().transpose();
        for step in &mut mesh.positions {
            for p in step {
                *p = x.transform_point3(*p);
            }
        }
        if let Some(normals) = &mut mesh.normals {
            for n in normals.iter_mut().flatten() {
                *n = (normal_matrix * *n).normalize_or_zero();
            }
        }
        // Tangents are surface directions (the linear part itself); a mirror reverses their
        // handedness (`geometry::interaction` does the same for instances).
        if let Some(tangents) = &mut mesh.tangents {
            let w = if x.matrix3.determinant() < 0.0 { -1.0 } else { 1.0 };
            for t in tangents {
                *t = (x.matrix3 * t.truncate()).extend(t.w * w);
            }
        }
        Ok(())
    }

    /// The instance placement of rigid motion `m` over `time_range`.
    pub(super) fn rigid_motion(
        &self,
        m: &MotionSpec,
        time_range: &TimeRange,
        key: &str,
    ) -> Result<Placement, SceneError> {
        let ks = format!("{key}.motion.keys");
        if m.keys.is_empty() {
            return Err(self.invalid(ks, "needs at least one key"));
        }
        let keys = match m.interpolation {
            Interpolation::Matrix => {
                let keys = m
                    .keys
                    .iter()
                    .enumerate()
                    .map(|(k, t)| self.transform(t, &format!("{ks}[{k}]")))
                    .collect::<Result<Vec<_>, _>>()?;
                InstanceMotion::Matrices(keys)
            }
            Interpolation::Quaternion => {
                let keys = m
                    .keys
                    .iter()
                    .enumerate()
                    .map(|(k, t)| {
                        let (tr, r, sc) = self.trs(t, &format!("{ks}[{k}]"))?;
                        Ok(QuatDecomposition::from_trs(tr, r, sc))
                    })
                    .collect::<Result<Vec<_>, SceneError>>()?;
                InstanceMotion::Quaternions(keys)
            }
        };
        if !m.keys.iter().any(|k| k.time.is_some()) {
            return Ok(Placement::Instance(Box::new(keys)));
        }
        // Keys at given times: resampled onto uniform steps over the time range.
        let mut times = Vec::new();
        for (k, t) in m.keys.iter().enumerate() {
            let time = t
                .time
                .ok_or_else(|| self.invalid(format!("{ks}[{k}].time"), "give every key a time, or none"))?;
            if times.last().is_some_and(|&l| l >= time.0) {
                return Err(self.invalid(format!("{ks}[{k}].time"), "key times must strictly increase"));
            }
            times.push(time.0);
        }
        Ok(Placement::Instance(Box::new(InstanceMotion::from_timed_keys(&times, &keys, time_range).0)))
    }

    /// Deforms `mesh` by vertex velocities `v`: two exact time steps over `time_range`.
    pub(super) fn deform(
        &self,
        mesh: &mut TriangleMesh,
        v: &VelocitySpec,
        time_range: &TimeRange,
        key: &str,
    ) -> Result<(), SceneError> {
        let vel: Vec<Vec3> = match v {
            VelocitySpec::One(v) => vec![v.0],
            VelocitySpec::PerVertex(vs) => vs.iter().map(|v| v.0).collect(),
        };
        if mesh.steps() != 1 {
            return Err(self.invalid(format!("{key}.velocity"), "cannot be combined with time steps"));
        }
        if vel.len() != 1 && vel.len() != mesh.positions[0].len() {
            return Err(self.invalid(
                format!("{key}.velocity"),
                format!("one vector, or one per vertex ({} here)", mesh.positions[0].len()),
            ));
        }
        mesh.positions = crate::geometry::motion::velocity_steps(&mesh.positions[0], &vel, time_range);
        if let Some(n) = &mut mesh.normals {
            if vel.len() == 1 {
                n.push(n[0].clone());
            } else {
                *n = mesh.positions.iter().map(|p| vertex_normals(p, &mesh.indices)).collect();
            }
        }
        Ok(())
    }

    /// Translation, rotation and scale of `t` (each optional).
    pub(super) fn trs(&self, t: &TransformSpec, key: &str) -> Result<(Vec3, Quat, Vec3), SceneError> {
        let translate = t.translate.map(|v| v.0).unwrap_or(Vec3::ZERO);
        let rotate = match &t.rotate {
            None => Quat::IDENTITY,
            Some(r) => {
                let axis = r
                    .axis
                    .0
                    .try_normalize()
                    .ok_or_else(|| self.invalid(format!("{key}.rotate.axis"), "must not be zero"))?;
                Quat::from_axis_angle(axis, r.degrees.0.to_radians())
            }
        };
        let scale = match t.scale {
            None => Vec3::ONE,
            Some(s) => s.rgb(),
        };
        if scale.abs().min_element() < 1e-12 {
            return Err(self.invalid(format!("{key}.scale"), "must not be zero"));
        }
        Ok((translate, rotate, scale))
    }

    /// The affine map `translate · rotate · scale` of `t`.
    pub(super) fn transform(&self, t: &TransformSpec, key: &str) -> Result<Affine3A, SceneError> {
        let (tr, r, s) = self.trs(t, key)?;
        Ok(Affine3A::from_scale_rotation_translation(s, r, tr))
    }
}

/// Area-weighted vertex normals of a triangle mesh (for per-vertex velocity deformation).
fn vertex_normals(positions: &[Vec3], indices: &[[u32; 3]]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; positions.len()];
    for t in indices {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += face;
        }
    }
    n.into_iter().map(|v| v.normalize_or_zero()).collect()
}
