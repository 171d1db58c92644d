//! The watertight ray/triangle test of the obvhs backend (Woop, Benthin, Wald 2013).

use glam::Vec3;

/// A ray prepared for the watertight triangle test: the axis permutation and shear of
/// Woop et al. 2013 (computed once per ray and space, not per triangle).
pub(super) struct ShearedRay {
    o: Vec3,
    /// `[kx, ky, kz]`: `kz` is the dominant direction axis; `kx, ky` keep the winding.
    k: [usize; 3],
    /// `(Sx, Sy, Sz)`: shear and scale that map the direction to `(0, 0, 1)`.
    pub(super) s: Vec3,
}

impl ShearedRay {
    #[inline]
    pub(super) fn new(o: Vec3, d: Vec3) -> Self {
        let a = d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let s = Vec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
        ShearedRay { o, k: [kx, ky, kz], s }
    }
}

/// Watertight, double-sided ray/triangle intersection: Woop, Benthin, Wald 2013, "Watertight
/// Ray/Triangle Intersection", Journal of Computer Graphics Techniques 2(1), 65–82.
///
/// The triangle is moved into the ray's sheared space, where the ray is the +z axis from the
/// origin; the 2D edge functions there have exact signs on shared edges and vertices (they are
/// recomputed in double precision when one is zero), so a ray through an edge or vertex of a
/// closed mesh hits at least one of the triangles sharing it.
///
/// Returns `(t, u, v)` with `p = (1−u−v)·v0 + u·v1 + v·v2` (Embree's barycentrics) if the ray
/// hits with `t_min < t ≤ t_max`; degenerate triangles never hit.
#[inline(always)]
pub(super) fn intersect_triangle(
    ray: &ShearedRay,
    tri: &[Vec3; 3],
    t_min: f32,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    let [kx, ky, kz] = ray.k;
    let s = ray.s;
    // Vertices relative to the ray origin, sheared so the ray runs along +z.
    let a = tri[0] - ray.o;
    let b = tri[1] - ray.o;
    let c = tri[2] - ray.o;
    let (ax, ay) = (a[kx] - s.x * a[kz], a[ky] - s.y * a[kz]);
    let (bx, by) = (b[kx] - s.x * b[kz], b[ky] - s.y * b[kz]);
    let (cx, cy) = (c[kx] - s.x * c[kz], c[ky] - s.y * c[kz]);

    // Scaled barycentrics (2D edge functions); redo in f64 if any is exactly zero.
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || w == 0.0 {
        let edge = |p: f32, q: f32, r: f32, s: f32| (p as f64 * q as f64 - r as f64 * s as f64) as f32;
        u = edge(cx, by, cy, bx);
        v = edge(ax, cy, ay, cx);
        w = edge(bx, ay, by, ax);
    }

    // Double-sided: outside only if the signs are mixed.
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }

    // Scaled hit distance, then the depth test on the true t.
    let t_scaled = u * (s.z * a[kz]) + v * (s.z * b[kz]) + w * (s.z * c[kz]);
    let rcp = 1.0 / det;
    let t = t_scaled * rcp;
    if t > t_min && t <= t_max {
        Some((t, v * rcp, w * rcp))
    } else {
        None
    }
}
