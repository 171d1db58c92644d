//! The A/B contract: Embree and obvhs give the same hits on the same geometry and motion.

use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use strata::accel::{self, Backend};
use strata::geometry::shapes;
use strata::geometry::Ray;
use strata::geometry::{Placement, Shape, TimeRange};

use crate::util;

#[test]
fn backends_agree_on_random_rays_with_motion() {
    // Seed 7 since the test was written. Measured over seeds 0..16 (1.6·10⁶ rays, 3.7·10⁵
    // hits): no hit/miss disagreement; a different primitive (an edge shared by two triangles)
    // on 1 hit in 23 000 in 2 seeds; the worst |Δt|/t 7·10⁻⁷ … 3.2·10⁻⁵ (seed 7: 2.2·10⁻⁶). The
    // bounds of `AbAgreement::assert_within_bounds` are Poisson upper limits from those rates,
    // p ≈ 10⁻³ or less of failing for a correct pair.
    util::ab_agreement(&util::motion_zoo(), 7, 100_000, false).assert_within_bounds("triangles");
}

/// The motion zoo with every mesh alpha-masked: an 8 × 8 alpha texture, transparent on the
/// texels with `(x + 2y) mod 5 = 0` (a fifth of them, in diagonal stripes), read at the meshes'
/// texture coordinates (the barycentrics where a mesh has none), and on the deforming quad also
/// vertex alphas `1, 1, 0.7, 0.7`.
fn masked_zoo() -> strata::geometry::Geometry {
    use std::sync::Arc;
    use strata::geometry::{AlphaMask, AlphaTexture, Meshes};
    use strata::material::Wrap;
    let mut g = util::motion_zoo();
    let alpha = (0..64).map(|i| if (i % 8 + 2 * (i / 8)) % 5 == 0 { 0.0 } else { 1.0 }).collect();
    let texture = AlphaTexture { width: 8, height: 8, alpha, wrap: [Wrap::Repeat; 2] };
    let mask = Arc::new(AlphaMask { cutoff: 0.5, factor: 1.0, texture: Some(texture) });
    let meshes: Meshes = g
        .meshes
        .iter()
        .map(|m| {
            let mut m = m.to_mesh();
            if m.steps() > 1 {
                m.alphas = Some(vec![1.0, 1.0, 0.7, 0.7]);
            }
            m.alpha_mask = Some(Arc::clone(&mask));
            m
        })
        .collect();
    g.meshes = meshes;
    g
}

#[test]
fn backends_agree_on_an_alpha_masked_animated_scene() {
    // Seed 5, chosen before the first run. The same bounds as the unmasked zoo (Poisson upper
    // limits, `AbAgreement::assert_within_bounds`) but for the share of rays that hit, which
    // the mask lowers: at least a tenth, as `batches_match` asks of its lanes.
    let g = masked_zoo();
    let a = util::ab_agreement(&g, 5, 100_000, true);
    eprintln!("masked zoo: {a:?}");
    assert!(a.hits > a.n / 10, "too few hits ({}) for a meaningful test", a.hits);
    assert!(a.disagree <= 2 && a.other_prim <= 5, "{a:?}");
    assert!(a.worst_dt < 1e-4 && a.worst_dp < 1e-4, "{a:?}");
    // The mask is in force: fewer hits than the unmasked zoo from the same rays.
    let plain = util::ab_agreement(&util::motion_zoo(), 5, 100_000, false);
    assert!(a.hits < plain.hits * 19 / 20, "masked {} vs plain {} hits", a.hits, plain.hits);
    // Packets (Embree's rtcIntersect/Occluded 4/8/16 call the filter with N lanes) answer as
    // single rays.
    batches_match(&g);
}

backend_test!(closed_mesh_is_watertight, |backend| {
    // Rays from inside a closed icosphere (static, then instanced and moving) never escape.
    let mut geometry = util::single(shapes::sphere(Vec3::ZERO, 1.0, 4), TimeRange::FULL);
    let accel = accel::build(backend, &geometry).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    for i in 0..100_000 {
        let o = util::direction(&mut rng) * rng.random_range(0.0f32..0.9);
        let d = util::direction(&mut rng);
        assert!(accel.intersect(&Ray::new(o, d, 0.5)).is_some(), "ray {i} from {o} along {d} escaped");
    }
    use glam::Quat;
    use strata::geometry::{InstanceMotion, QuatDecomposition};
    geometry.objects[0].placement = Placement::Instance(Box::new(InstanceMotion::Quaternions(vec![
        QuatDecomposition::from_trs(Vec3::ZERO, Quat::IDENTITY, Vec3::ONE),
        QuatDecomposition::from_trs(Vec3::new(1.0, 0.0, 0.0), Quat::from_rotation_y(1.0), Vec3::ONE),
    ])));
    let accel = accel::build(backend, &geometry).unwrap();
    for i in 0..20_000 {
        let time: f32 = rng.random_range(0.0..1.0);
        let centre = Vec3::new(time, 0.0, 0.0);
        let o = centre + util::direction(&mut rng) * rng.random_range(0.0f32..0.9);
        let d = util::direction(&mut rng);
        assert!(accel.intersect(&Ray::new(o, d, time)).is_some(), "moving: ray {i} escaped");
    }
});

/// Share of rays aimed exactly at the mesh's vertices (where 5–6 triangles meet) that escape.
fn vertex_aimed_escapes(backend: Backend) -> f64 {
    let geometry = util::single(shapes::sphere(Vec3::ZERO, 1.0, 4), TimeRange::FULL);
    let accel = accel::build(backend, &geometry).unwrap();
    let vertices = &geometry.meshes.get(0).to_mesh().positions[0];
    let mut rng = Pcg64Mcg::seed_from_u64(12);
    let n = 50_000;
    let escaped = (0..n)
        .filter(|i| {
            let o = util::direction(&mut rng) * rng.random_range(0.0f32..0.9);
            let d = (vertices[i % vertices.len()] - o).normalize();
            accel.intersect(&Ray::new(o, d, 0.5)).is_none()
        })
        .count();
    escaped as f64 / n as f64
}

#[test]
fn vertex_aimed_rays_obvhs_is_watertight_embree_nearly() {
    // obvhs uses Woop, Benthin & Wald's watertight test (with its double-precision fallback):
    // no ray through a vertex escapes. Embree's robust mode (Plücker test, no fallback) lets
    // about 0.25% through on this mesh, against about 11% without the robust flag; we bound it
    // so that a regression (e.g. losing RTC_SCENE_FLAG_ROBUST) fails.
    let bvh = vertex_aimed_escapes(Backend::Bvh);
    let embree = vertex_aimed_escapes(Backend::Embree);
    eprintln!("vertex-aimed escapes: bvh {bvh:.5}, embree {embree:.5}");
    assert_eq!(bvh, 0.0, "obvhs leaks at vertices");
    assert!(embree < 0.01, "Embree leaks {embree} of vertex-aimed rays: is the scene robust?");
}

/// The batch queries answer each lane as the single-ray queries do, with lanes masked off by
/// `valid` (and the tail of a short last packet) left out, on both backends: random rays
/// through the motion zoo (every object moves) and a static icosphere, in batches of 1 to 3
/// packets, every third lane masked off.
///
/// Hit or miss, occlusion and the primitive hit are always the same. The last bits of `t`, `u`
/// and `v` are too on static geometry, but on moving geometry Embree's packet kernels
/// interpolate the time steps with other rounding than its single-ray kernels (measured on
/// Embree 3.13.5 AVX2, seed 23: 49 of 16 624 lanes, all on moving objects, |Δu|, |Δv| ≤ 6·10⁻⁷,
/// |Δt|/t ≤ 10⁻⁷; on Embree 3.13.5 AVX-512, 16 wide: 93 of 32 496 lanes, |Δt|/t ≤ 10⁻⁶ and
/// |Δu|, |Δv| up to 1.3·10⁻⁵ on a box scaled to 0.2 whose matrix keys spin it), so there they are
/// bounded instead, both relative to the hit distance: 10⁻⁵ on `t`, and 10⁻⁵ on the distance
/// between the surface points the two barycentrics name on the triangle at the ray's time
/// (barycentrics themselves grow as the triangle shrinks: the spun box's 1.3·10⁻⁵ is 5·10⁻⁶
/// apart in world space at t = 5.3, 10⁻⁶ of the distance); `u`, `v` within 10⁻⁵ on non-meshes.
#[test]
fn batch_queries_match_single_ray_queries() {
    let zoo = util::motion_zoo();
    let ball = util::single(shapes::sphere(Vec3::new(0.0, 0.0, -4.0), 2.0, 3), TimeRange::FULL);
    for geometry in [zoo, ball] {
        batches_match(&geometry);
    }
}

fn batches_match(geometry: &strata::geometry::Geometry) {
    let moving = |object: u32| {
        let o = &geometry.objects[object as usize];
        matches!(o.placement, Placement::Instance(_)) || geometry.shape_steps(o.shape) > 1
    };
    let mut rng = Pcg64Mcg::seed_from_u64(23);
    for backend in Backend::ALL {
        let accel = accel::build(backend, geometry).unwrap();
        let w = accel.batch_width();
        assert!((1..=accel::MAX_BATCH).contains(&w), "{backend}: batch width {w}");
        let (mut hits, mut lanes, mut static_hits, mut inexact) = (0usize, 0usize, 0usize, 0usize);
        for round in 0..2000 {
            let n = 1 + round % (3 * w);
            let rays: Vec<Ray> = (0..n).map(|_| util::ab_ray(&mut rng)).collect();
            let valid: Vec<bool> = (0..n).map(|i| (i + round) % 3 != 0).collect();
            let mut got = vec![None; n];
            let mut occ = vec![true; n];
            accel.intersect_batch(&rays, &valid, &mut got);
            accel.occluded_batch(&rays, &valid, &mut occ);
            for i in 0..n {
                if !valid[i] {
                    assert!(got[i].is_none() && !occ[i], "{backend}: masked lane {i} of {n} was traced");
                    continue;
                }
                lanes += 1;
                let single = accel.intersect(&rays[i]);
                assert_eq!(occ[i], accel.occluded(&rays[i]), "{backend}: occluded differs on {:?}", rays[i]);
                match (got[i], single) {
                    (None, None) => {}
                    (Some(a), Some(b)) => {
                        hits += 1;
                        assert_eq!(
                            (a.geom_id, a.prim_id),
                            (b.geom_id, b.prim_id),
                            "{backend}: {:?}",
                            rays[i]
                        );
                        if !moving(b.geom_id) {
                            static_hits += 1;
                            assert_eq!(a, b, "{backend}: static hit differs on {:?}", rays[i]);
                        } else if a != b {
                            inexact += 1;
                            // The surface points the barycentrics name, on the triangle at the
                            // ray's time: barycentrics scale with 1/the triangle's size, points
                            // do not.
                            let o = &geometry.objects[b.geom_id as usize];
                            let surface_close = if matches!(o.shape, Shape::Mesh(_)) {
                                let [p0, p1, p2] =
                                    geometry.world_triangle(b.geom_id, b.prim_id, rays[i].time);
                                let at = |h: &accel::Hit| p0 + (p1 - p0) * h.u + (p2 - p0) * h.v;
                                at(&a).distance(at(&b)) <= 1e-5 * b.t * rays[i].d.length()
                            } else {
                                (a.u - b.u).abs() <= 1e-5 && (a.v - b.v).abs() <= 1e-5
                            };
                            let close = (a.t - b.t).abs() <= 1e-5 * b.t && surface_close;
                            assert!(close, "{backend}: moving hit {a:?} vs {b:?} on {:?}", rays[i]);
                        }
                    }
                    (a, b) => panic!("{backend}: batch {a:?} vs single {b:?} on {:?}", rays[i]),
                }
            }
        }
        eprintln!(
            "{backend}: width {w}, {lanes} lanes, {hits} hits ({static_hits} static), {inexact} inexact"
        );
        assert!(hits > lanes / 10, "{backend}: too few hits ({hits})");
        if backend == Backend::Bvh {
            assert_eq!(inexact, 0, "bvh batches are its single-ray queries");
        }
    }
}
