//! Warps from the unit square to common domains, each with its pdf and (where cheap) its
//! inverse, named after Mitsuba 3's `include/mitsuba/core/warp.h`.
//!
//! Conventions: a warp takes the uniform numbers `u ∈ [0, 1)²` and returns the warped value;
//! `*_pdf` is the density of that value with respect to the natural measure of the target
//! (area for planar domains, solid angle for directions), and `*_to_square` is the inverse map.
//! Directions use the local shading frame with `+z` as the normal.
//!
//! References: Shirley & Chiu 1997, "A Low Distortion Map Between Disk and Square" (concentric
//! disk); Malley's method for the cosine hemisphere (pbrt-v4 §A.5.3); Heitz 2019, "A
//! Low-Distortion Map Between Triangle and Square" (uniform triangle, as in pbrt-v4 §A.5.4);
//! pbrt-v4 §A.5 for the sphere, hemisphere and cone; the regular polygon is a uniformly chosen
//! sector warped with the triangle map (polygonal camera apertures).

use std::f32::consts::{FRAC_1_PI, FRAC_PI_2, FRAC_PI_4, PI, TAU};

use glam::{Vec2, Vec3};

const INV_TAU: f32 = 0.5 * FRAC_1_PI;
const INV_FOUR_PI: f32 = 0.25 * FRAC_1_PI;

#[inline]
fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

/// `atan2` mapped to `[0, 2π)`.
#[inline]
fn phi_of(x: f32, y: f32) -> f32 {
    let phi = y.atan2(x);
    if phi < 0.0 {
        phi + TAU
    } else {
        phi
    }
}

// ---------------------------------------------------------------------------------------------
// Disk

/// Shirley–Chiu concentric map from the square to the unit disk.
#[inline]
pub fn square_to_uniform_disk_concentric(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, FRAC_PI_4 * (o.y / o.x))
    } else {
        (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
    };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// Density of [`square_to_uniform_disk_concentric`] (per unit area).
#[inline]
pub fn square_to_uniform_disk_concentric_pdf(p: Vec2) -> f32 {
    if p.length_squared() <= 1.0 {
        FRAC_1_PI
    } else {
        0.0
    }
}

/// Inverse of [`square_to_uniform_disk_concentric`].
#[inline]
pub fn uniform_disk_concentric_to_square(p: Vec2) -> Vec2 {
    let r = p.length();
    let mut phi = p.y.atan2(p.x);
    if phi < -FRAC_PI_4 {
        phi += TAU;
    }
    let (a, b) = if phi < FRAC_PI_4 {
        (r, phi * r / FRAC_PI_4)
    } else if phi < 3.0 * FRAC_PI_4 {
        (-(phi - FRAC_PI_2) * r / FRAC_PI_4, r)
    } else if phi < 5.0 * FRAC_PI_4 {
        (-r, (phi - PI) * -r / FRAC_PI_4)
    } else {
        (-(phi - 3.0 * FRAC_PI_2) * -r / FRAC_PI_4, -r)
    };
    Vec2::new(0.5 * (a + 1.0), 0.5 * (b + 1.0))
}

// ---------------------------------------------------------------------------------------------
// Sphere, hemisphere, cone

/// Uniform direction on the unit sphere.
#[inline]
pub fn square_to_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = (TAU * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Density of [`square_to_uniform_sphere`] (per steradian).
#[inline]
pub fn square_to_uniform_sphere_pdf(_v: Vec3) -> f32 {
    INV_FOUR_PI
}

/// Inverse of [`square_to_uniform_sphere`].
#[inline]
pub fn uniform_sphere_to_square(v: Vec3) -> Vec2 {
    Vec2::new(0.5 * (1.0 - v.z), phi_of(v.x, v.y) * INV_TAU)
}

/// Uniform direction on the `+z` hemisphere.
#[inline]
pub fn square_to_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = (TAU * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Density of [`square_to_uniform_hemisphere`] (per steradian).
#[inline]
pub fn square_to_uniform_hemisphere_pdf(v: Vec3) -> f32 {
    if v.z >= 0.0 {
        INV_TAU
    } else {
        0.0
    }
}

/// Inverse of [`square_to_uniform_hemisphere`].
#[inline]
pub fn uniform_hemisphere_to_square(v: Vec3) -> Vec2 {
    Vec2::new(v.z, phi_of(v.x, v.y) * INV_TAU)
}

/// Cosine-weighted direction on the `+z` hemisphere (Malley's method on the concentric disk).
#[inline]
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = square_to_uniform_disk_concentric(u);
    Vec3::new(d.x, d.y, safe_sqrt(1.0 - d.length_squared()))
}

/// Density of [`square_to_cosine_hemisphere`]: `cos θ / π`.
#[inline]
pub fn square_to_cosine_hemisphere_pdf(v: Vec3) -> f32 {
    v.z.max(0.0) * FRAC_1_PI
}

/// Inverse of [`square_to_cosine_hemisphere`].
#[inline]
pub fn cosine_hemisphere_to_square(v: Vec3) -> Vec2 {
    uniform_disk_concentric_to_square(Vec2::new(v.x, v.y))
}

/// Uniform direction in the cone of half-angle `acos(cos_theta_max)` around `+z`.
#[inline]
pub fn square_to_uniform_cone(u: Vec2, cos_theta_max: f32) -> Vec3 {
    let z = 1.0 - u.x * (1.0 - cos_theta_max);
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = (TAU * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Density of [`square_to_uniform_cone`] (per steradian).
#[inline]
pub fn square_to_uniform_cone_pdf(v: Vec3, cos_theta_max: f32) -> f32 {
    if v.z >= cos_theta_max && cos_theta_max < 1.0 {
        INV_TAU / (1.0 - cos_theta_max)
    } else {
        0.0
    }
}

/// Inverse of [`square_to_uniform_cone`].
#[inline]
pub fn uniform_cone_to_square(v: Vec3, cos_theta_max: f32) -> Vec2 {
    Vec2::new((1.0 - v.z) / (1.0 - cos_theta_max), phi_of(v.x, v.y) * INV_TAU)
}

// ---------------------------------------------------------------------------------------------
// Triangle and polygon

/// Uniform barycentrics `(b0, b1)` on a triangle (Heitz 2019; `b2 = 1 − b0 − b1`).
///
/// As a point of the reference triangle `(0,0), (1,0), (0,1)` its density is 2.
#[inline]
pub fn square_to_uniform_triangle(u: Vec2) -> Vec2 {
    if u.x < u.y {
        let b0 = 0.5 * u.x;
        Vec2::new(b0, u.y - b0)
    } else {
        let b1 = 0.5 * u.y;
        Vec2::new(u.x - b1, b1)
    }
}

/// Density of [`square_to_uniform_triangle`] over the reference triangle.
#[inline]
pub fn square_to_uniform_triangle_pdf(b: Vec2) -> f32 {
    if b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 {
        2.0
    } else {
        0.0
    }
}

/// Inverse of [`square_to_uniform_triangle`].
#[inline]
pub fn uniform_triangle_to_square(b: Vec2) -> Vec2 {
    if b.x < b.y {
        Vec2::new(2.0 * b.x, b.y + b.x)
    } else {
        Vec2::new(b.x + b.y, 2.0 * b.y)
    }
}

/// Area of the regular `n`-gon inscribed in the unit circle.
#[inline]
pub fn regular_polygon_area(n_sides: u32) -> f32 {
    0.5 * n_sides as f32 * (TAU / n_sides as f32).sin()
}

#[inline]
fn polygon_vertex(k: u32, n_sides: u32) -> Vec2 {
    let (s, c) = (TAU * k as f32 / n_sides as f32).sin_cos();
    Vec2::new(c, s)
}

/// Barycentrics `(b_k, b_k+1)` of `p` in sector `k` (the triangle `0, v_k, v_k+1`).
#[inline]
fn sector_barycentrics(p: Vec2, k: u32, n_sides: u32) -> Vec2 {
    let (a, b) = (polygon_vertex(k, n_sides), polygon_vertex(k + 1, n_sides));
    // Solve p = s·a + t·b.
    let det = a.x * b.y - a.y * b.x;
    Vec2::new((p.x * b.y - p.y * b.x) / det, (a.x * p.y - a.y * p.x) / det)
}

/// The sector index and its barycentrics `(b_k, b_k+1)` of `p` in the regular `n`-gon.
#[inline]
fn polygon_sector(p: Vec2, n_sides: u32) -> (u32, Vec2) {
    let sector = TAU / n_sides as f32;
    let k = ((phi_of(p.x, p.y) / sector) as u32).min(n_sides - 1);
    let b = sector_barycentrics(p, k, n_sides);
    // Points within rounding of a sector boundary: trust the barycentrics' signs over atan2.
    if b.y < 0.0 {
        let k = (k + n_sides - 1) % n_sides;
        (k, sector_barycentrics(p, k, n_sides))
    } else if b.x < 0.0 {
        let k = (k + 1) % n_sides;
        (k, sector_barycentrics(p, k, n_sides))
    } else {
        (k, b)
    }
}

/// Uniform point in the regular `n`-gon (`n ≥ 3`) inscribed in the unit circle, vertex 0 at
/// `(1, 0)`: the shape of a polygonal camera aperture.
#[inline]
pub fn square_to_regular_polygon(u: Vec2, n_sides: u32) -> Vec2 {
    debug_assert!(n_sides >= 3);
    let t = u.x * n_sides as f32;
    let k = (t as u32).min(n_sides - 1);
    let ux = (t - k as f32).min(super::hash::ONE_MINUS_EPSILON);
    let b = square_to_uniform_triangle(Vec2::new(ux, u.y));
    b.x * polygon_vertex(k, n_sides) + b.y * polygon_vertex(k + 1, n_sides)
}

/// Density of [`square_to_regular_polygon`] (per unit area).
#[inline]
pub fn square_to_regular_polygon_pdf(p: Vec2, n_sides: u32) -> f32 {
    let (_, b) = polygon_sector(p, n_sides);
    if b.x >= -1e-6 && b.y >= -1e-6 && b.x + b.y <= 1.0 + 1e-6 {
        1.0 / regular_polygon_area(n_sides)
    } else {
        0.0
    }
}

/// Inverse of [`square_to_regular_polygon`].
#[inline]
pub fn regular_polygon_to_square(p: Vec2, n_sides: u32) -> Vec2 {
    let (k, b) = polygon_sector(p, n_sides);
    let u = uniform_triangle_to_square(b.max(Vec2::ZERO));
    Vec2::new((k as f32 + u.x) / n_sides as f32, u.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: u32) -> impl Iterator<Item = Vec2> {
        (0..n * n)
            .map(move |i| Vec2::new(((i % n) as f32 + 0.37) / n as f32, ((i / n) as f32 + 0.61) / n as f32))
    }

    #[test]
    fn inverses_round_trip() {
        for u in grid(23) {
            let close =
                |a: Vec2, what: &str| assert!((a - u).abs().max_element() < 2e-4, "{what}: {u} -> {a}");
            close(uniform_disk_concentric_to_square(square_to_uniform_disk_concentric(u)), "disk");
            close(uniform_sphere_to_square(square_to_uniform_sphere(u)), "sphere");
            close(uniform_hemisphere_to_square(square_to_uniform_hemisphere(u)), "hemisphere");
            close(cosine_hemisphere_to_square(square_to_cosine_hemisphere(u)), "cosine");
            close(uniform_cone_to_square(square_to_uniform_cone(u, 0.3), 0.3), "cone");
            close(uniform_triangle_to_square(square_to_uniform_triangle(u)), "triangle");
            for n in [3, 5, 6] {
                close(regular_polygon_to_square(square_to_regular_polygon(u, n), n), "polygon");
            }
        }
    }

    #[test]
    fn samples_lie_where_the_pdf_is_positive() {
        for u in grid(17) {
            assert!(square_to_uniform_disk_concentric_pdf(square_to_uniform_disk_concentric(u)) > 0.0);
            assert!(square_to_cosine_hemisphere_pdf(square_to_cosine_hemisphere(u)) > 0.0);
            assert!(square_to_uniform_cone_pdf(square_to_uniform_cone(u, 0.8), 0.8) > 0.0);
            assert!(square_to_uniform_triangle_pdf(square_to_uniform_triangle(u)) > 0.0);
            assert!(square_to_regular_polygon_pdf(square_to_regular_polygon(u, 5), 5) > 0.0);
            let v = square_to_uniform_sphere(u);
            assert!((v.length() - 1.0).abs() < 1e-5);
        }
        assert_eq!(square_to_uniform_hemisphere_pdf(Vec3::new(0.0, 0.0, -1.0)), 0.0);
        assert_eq!(square_to_regular_polygon_pdf(Vec2::new(0.99, 0.5), 4), 0.0);
    }

    #[test]
    fn polygon_area_matches_known_shapes() {
        assert!((regular_polygon_area(4) - 2.0).abs() < 1e-6);
        assert!((regular_polygon_area(6) - 1.5 * 3f32.sqrt()).abs() < 1e-5);
    }
}
