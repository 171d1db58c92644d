//! The surface at a hit point, computed from a backend's preliminary [`Hit`] by shared code, at
//! the ray's time (pbrt-v4 §6.5.3 "Triangle intersection: interaction"; Mitsuba 3
//! `compute_surface_interaction`).

use glam::{Vec2, Vec3, Vec4};

use super::disk::disk_surface;
use super::ray::{Hit, Ray};
use super::segment::capsule_surface;
use super::sphere::sphere_uv;
use super::{Geometry, Placement, Shape};

/// Position, normals and texture coordinates of a surface point.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInteraction {
    /// World-space position, interpolated from the triangle at the ray's time.
    pub p: Vec3,
    /// Geometric normal: `normalize((v1 − v0) × (v2 − v0))`, the triangle's front side.
    pub ng: Vec3,
    /// Shading normal, on the same side as `ng`.
    pub ns: Vec3,
    pub uv: Vec2,
    /// The interpolated vertex colour (1 where the mesh has none).
    pub color: Vec3,
    /// The interpolated world-space tangent (`xyz`, not normalised) and the handedness `w` (±1)
    /// of the bitangent `w · (ns × t)`, for a normal map ([`crate::material::NormalMap`]);
    /// zero where the mesh has no tangents (and on analytic shapes).
    pub tangent: Vec4,
    /// The object that was hit (index into `Geometry::objects`).
    pub object: u32,
    pub prim: u32,
    /// The ray's time.
    pub time: f32,
    /// Whether the surface may emit here: false on the dark end caps of capsule segments
    /// (`geometry::segment`), true everywhere else.
    pub emits: bool,
}

impl Geometry {
    /// The surface interaction for `hit` along `ray` (see the module doc).
    #[inline]
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let object = &self.objects[hit.geom_id as usize];
        let mesh = match object.shape {
            Shape::Mesh(m) => self.meshes.get(m),
            Shape::Spheres(s) => return self.sphere_interaction(ray, hit, s),
            Shape::Segments(s) => return self.segment_interaction(ray, hit, s),
            Shape::Disks(s) => return self.disk_interaction(ray, hit, s),
        };
        let [v0, v1, v2] = Self::placed_triangle(object, &mesh, hit.prim_id, ray.time);
        let (u, v) = (hit.u, hit.v);
        let p = v0 * (1.0 - u - v) + v1 * u + v2 * v;
        let ng = (v1 - v0).cross(v2 - v0).normalize_or_zero();
        // Whether the interpolated normal was turned to `ng`'s side (the tangent's handedness
        // then turns too, so the bitangent keeps pointing along increasing `v`).
        let mut flipped = false;
        let ns = match mesh.shading_normal_at(hit.prim_id, u, v, &object.time_range, ray.time) {
            Some(n_obj) => {
                let n = match &object.placement {
                    Placement::World => n_obj,
                    Placement::Instance(m) => {
                        let x = m.at(&object.time_range, ray.time);
                        x.matrix3.inverse().transpose() * n_obj
                    }
                }
                .normalize_or_zero();
                if n == Vec3::ZERO {
                    ng
                } else if n.dot(ng) < 0.0 {
                    flipped = true;
                    -n
                } else {
                    n
                }
            }
            None => ng,
        };
        // A tangent is a surface direction: it maps by the linear part itself; a mirroring
        // map (negative determinant) reverses the handedness, as `(M⁻ᵀn) × (Mt)` is then
        // `−M(n × t)` up to scale.
        let tangent = match mesh.tangent_at(hit.prim_id, u, v) {
            None => Vec4::ZERO,
            Some(t) => {
                let (xyz, mirror) = match &object.placement {
                    Placement::World => (t.truncate(), false),
                    Placement::Instance(m) => {
                        let x = m.at(&object.time_range, ray.time);
                        (x.matrix3 * t.truncate(), x.matrix3.determinant() < 0.0)
                    }
                };
                xyz.extend(if mirror != flipped { -t.w } else { t.w })
            }
        };
        let uv = mesh.uv_at(hit.prim_id, u, v);
        let color = match mesh.colors() {
            Some(c) => {
                let idx = mesh.triangle(hit.prim_id);
                c[idx[0] as usize] * (1.0 - u - v) + c[idx[1] as usize] * u + c[idx[2] as usize] * v
            }
            None => Vec3::ONE,
        };
        SurfaceInteraction {
            p,
            ng,
            ns,
            uv,
            color,
            tangent,
            object: hit.geom_id,
            prim: hit.prim_id,
            time: ray.time,
            emits: true,
        }
    }
}

impl Geometry {
    /// The surface of an analytic sphere at `hit` (`geometry::sphere`, "Hit semantics"): in the
    /// sphere's object space at the ray's time, from `t` alone.
    #[inline]
    fn sphere_interaction(&self, ray: &Ray, hit: &Hit, set: u32) -> SurfaceInteraction {
        let object = &self.objects[hit.geom_id as usize];
        let (c, r) = self.spheres[set as usize].sphere_at(hit.prim_id, &object.time_range, ray.time);
        let p_world = ray.at(hit.t);
        let (p, n_obj, ng) = match &object.placement {
            Placement::World => {
                let n = (p_world - c).normalize_or_zero();
                (c + n * r, n, n)
            }
            Placement::Instance(m) => {
                let x = m.at(&object.time_range, ray.time);
                let n = (x.inverse().transform_point3(p_world) - c).normalize_or_zero();
                let ng = (x.matrix3.inverse().transpose() * n).normalize_or_zero();
                (x.transform_point3(c + n * r), n, ng)
            }
        };
        SurfaceInteraction {
            p,
            ng,
            ns: ng,
            uv: sphere_uv(n_obj),
            color: Vec3::ONE,
            tangent: Vec4::ZERO,
            object: hit.geom_id,
            prim: hit.prim_id,
            time: ray.time,
            emits: true,
        }
    }

    /// The surface of an analytic disk at `hit` (`geometry::disk`, "Hit semantics"): in its
    /// object space at the ray's time, from `t` alone.
    #[inline]
    fn disk_interaction(&self, ray: &Ray, hit: &Hit, set: u32) -> SurfaceInteraction {
        let object = &self.objects[hit.geom_id as usize];
        let (c, n, r) = self.disks[set as usize].disk_at(hit.prim_id, &object.time_range, ray.time);
        let p_world = ray.at(hit.t);
        let (p, ng, uv) = match &object.placement {
            Placement::World => {
                let (p, uv) = disk_surface(p_world, c, n, r);
                (p, n, uv)
            }
            Placement::Instance(m) => {
                let x = m.at(&object.time_range, ray.time);
                let (p, uv) = disk_surface(x.inverse().transform_point3(p_world), c, n, r);
                let ng = (x.matrix3.inverse().transpose() * n).normalize_or_zero();
                (x.transform_point3(p), ng, uv)
            }
        };
        SurfaceInteraction {
            p,
            ng,
            ns: ng,
            uv,
            color: Vec3::ONE,
            tangent: Vec4::ZERO,
            object: hit.geom_id,
            prim: hit.prim_id,
            time: ray.time,
            emits: true,
        }
    }

    /// The surface of a capsule segment at `hit` (`geometry::segment`, "Hit semantics"): in
    /// its object space at the ray's time, from `t` alone.
    #[inline]
    fn segment_interaction(&self, ray: &Ray, hit: &Hit, set: u32) -> SurfaceInteraction {
        let object = &self.objects[hit.geom_id as usize];
        let (a, b, r) = self.segments[set as usize].segment_at(hit.prim_id, &object.time_range, ray.time);
        let p_world = ray.at(hit.t);
        let (p, ng, uv, side) = match &object.placement {
            Placement::World => capsule_surface(p_world, a, b, r),
            Placement::Instance(m) => {
                let x = m.at(&object.time_range, ray.time);
                let (p, n, uv, side) = capsule_surface(x.inverse().transform_point3(p_world), a, b, r);
                let ng = (x.matrix3.inverse().transpose() * n).normalize_or_zero();
                (x.transform_point3(p), ng, uv, side)
            }
        };
        SurfaceInteraction {
            p,
            ng,
            ns: ng,
            uv,
            color: Vec3::ONE,
            tangent: Vec4::ZERO,
            object: hit.geom_id,
            prim: hit.prim_id,
            time: ray.time,
            emits: side,
        }
    }
}

/// Offsets a ray origin off the surface at `p` with normal `n`, towards `w`, by an amount that
/// scales with the point's magnitude (float error grows with it; pbrt-v4 §6.8.6 in spirit).
#[inline]
pub fn offset_origin(p: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    let eps = 1e-4 * p.abs().max_element().max(1.0);
    if n.dot(w) >= 0.0 {
        p + n * eps
    } else {
        p - n * eps
    }
}
