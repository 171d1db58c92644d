//! Motion: a ray at time t hits where the analytic moving object is at t, on both backends.

use glam::{Affine3A, Quat, Vec3};
use strata::accel;
use strata::geometry::shapes;
use strata::geometry::Ray;
use strata::geometry::{
    Geometry, InstanceMotion, Object, Placement, QuatDecomposition, Shape, TimeRange, TriangleMesh,
};

use crate::util;

/// A thin wall at x ∈ [-1, 1] (a quad in the plane z = 0) facing +z.
fn wall() -> TriangleMesh {
    shapes::quad(&[
        Vec3::new(-1.0, -0.05, 0.0),
        Vec3::new(1.0, -0.05, 0.0),
        Vec3::new(1.0, 0.05, 0.0),
        Vec3::new(-1.0, 0.05, 0.0),
    ])
}

backend_test!(deforming_mesh_is_where_its_steps_say, |backend| {
    // A quad at z = -1, -2, -4 at its three steps: depth is piecewise linear in time.
    let q = |z: f32| {
        vec![
            Vec3::new(-1.0, -1.0, z),
            Vec3::new(1.0, -1.0, z),
            Vec3::new(1.0, 1.0, z),
            Vec3::new(-1.0, 1.0, z),
        ]
    };
    let mut mesh = shapes::quad(&q(-1.0));
    mesh.positions = vec![q(-1.0), q(-2.0), q(-4.0)];
    let accel = accel::build(backend, &util::single(mesh, TimeRange::FULL)).unwrap();
    for (time, depth) in [(0.0, 1.0), (0.25, 1.5), (0.5, 2.0), (0.75, 3.0), (1.0, 4.0)] {
        let hit = accel.intersect(&Ray::new(Vec3::new(0.3, 0.2, 0.0), Vec3::NEG_Z, time)).unwrap();
        assert!((hit.t - depth).abs() < 1e-4, "time {time}: t = {}, expected {depth}", hit.t);
    }
});

backend_test!(time_ranges_are_half_open, |backend| {
    let mesh = wall();
    let range = TimeRange { start: 0.25, end: 0.75 };
    let accel = accel::build(backend, &util::single(mesh, range)).unwrap();
    let ray = |t| Ray::new(Vec3::new(0.0, 0.0, 1.0), Vec3::NEG_Z, t);
    for (t, expect) in [
        (0.0, false),
        (0.2499, false),
        (0.25, true),
        (0.5, true),
        (0.7499, true),
        (0.75, false),
        (1.0, false),
    ] {
        assert_eq!(accel.intersect(&ray(t)).is_some(), expect, "time {t}");
    }
});

backend_test!(translation_keys_move_the_object, |backend| {
    let keys = vec![
        Affine3A::from_translation(Vec3::new(-2.0, 0.0, -3.0)),
        Affine3A::from_translation(Vec3::new(2.0, 0.0, -3.0)),
    ];
    let geometry = Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![shapes::unit_box()].into(),
        objects: vec![Object {
            shape: Shape::Mesh(0),
            placement: Placement::Instance(Box::new(InstanceMotion::Matrices(keys))),
            time_range: TimeRange::FULL,
        }],
    };
    let accel = accel::build(backend, &geometry).unwrap();
    for time in [0.0f32, 0.3, 0.5, 0.9] {
        let centre_x = -2.0 + 4.0 * time;
        // Just inside each side of the moving box: hit; just outside: miss.
        for (dx, expect) in [(0.98, true), (-0.98, true), (1.02, false), (-1.02, false)] {
            let ray = Ray::new(Vec3::new(centre_x + dx, 0.0, 0.0), Vec3::NEG_Z, time);
            let hit = accel.intersect(&ray);
            assert_eq!(hit.is_some(), expect, "time {time}, dx {dx}");
            if let Some(h) = hit {
                assert!((h.t - 2.0).abs() < 1e-4, "front face at z = -2, got t = {}", h.t);
            }
        }
    }
});

/// Where the tip of a bar of half-length 1, spinning 90° about z, is seen half-way.
fn spinning_bar_tip(backend: strata::accel::Backend, motion: InstanceMotion) -> f32 {
    let geometry = Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![wall()].into(),
        objects: vec![Object {
            shape: Shape::Mesh(0),
            placement: Placement::Instance(Box::new(motion)),
            time_range: TimeRange::FULL,
        }],
    };
    let accel = accel::build(backend, &geometry).unwrap();
    // March along the 45° diagonal at t = 0.5: the last radius that still hits is the tip.
    let dir = Vec3::new(1.0, 1.0, 0.0).normalize();
    let mut tip = 0.0;
    for i in 0..=2000 {
        let r = i as f32 * 0.001;
        let o = dir * r + Vec3::Z;
        if accel.intersect(&Ray::new(o, Vec3::NEG_Z, 0.5)).is_some() {
            tip = r;
        }
    }
    tip
}

backend_test!(quaternion_spin_keeps_length_matrix_spin_shrinks, |backend| {
    let a = QuatDecomposition::default();
    let b = QuatDecomposition {
        rotation: Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        ..Default::default()
    };
    let quat = spinning_bar_tip(backend, InstanceMotion::Quaternions(vec![a, b]));
    let matrix = spinning_bar_tip(backend, InstanceMotion::Matrices(vec![a.to_affine(), b.to_affine()]));
    // Slerp: the bar is at 45° with its full half-length 1 (the tip of a 0.1-wide bar reaches
    // a little past 1 on the diagonal only by its width, which the 45° line crosses at r ≈ 1).
    assert!((quat - 1.0).abs() < 0.01, "quaternion tip at {quat}");
    // Linear matrix blending: the half-way matrix is (R0 + R1)/2, which scales by cos 45°.
    assert!((matrix - std::f32::consts::FRAC_1_SQRT_2).abs() < 0.01, "matrix tip at {matrix}");
});

// -------------------------------------------------------------------------------------------
// Motion over an open shutter: time-averaged coverage against closed forms (issue 12 item 4)
//
// Each scene has one emitter of radiance 1 and nothing else lit (max depth 1), the box filter
// and the independent sampler, so every camera sample is a Bernoulli trial whose success
// probability is the pixel's exact coverage p averaged over pixel area and shutter time: a
// pixel's mean over N samples has σ² = p(1 − p)/N, with p the analytic answer (not the image's
// own sample variance, which is 0 wherever every sample agrees). The tests sum pixels into
// regions (angular sectors of a ring, image columns) and z-test each region's sum against the
// analytic sum, σ² = Σ p(1 − p)/N, at a family-wise α = 0.01 (Šidák over the regions).
// Seeds: 1 for every render, fixed before the first run (the first seed; none was tried).

use strata::sampling::SamplerType;
use strata::scene::LoadedScene;
use strata::stats::{normal_quantile, sidak_alpha};

/// Samples per pixel of the coverage renders.
const COVERAGE_SPP: u32 = 256;

/// Renders `text` on `backend` with [`COVERAGE_SPP`] independent samples, seed 1, and returns
/// channel 0 of every pixel, row by row.
fn coverage_image(text: &str, backend: strata::accel::Backend) -> (LoadedScene, Vec<f64>) {
    coverage_of(util::parse(text), backend)
}

/// [`coverage_image`] of a scene already loaded (`tests/gltf_animation.rs` loads its own, with
/// a glTF camera beside it).
pub(crate) fn coverage_of(
    mut scene: LoadedScene,
    backend: strata::accel::Backend,
) -> (LoadedScene, Vec<f64>) {
    let f = &mut scene.settings.film;
    (f.spp, f.seed, f.sampler) = (COVERAGE_SPP, 1, SamplerType::Independent);
    let film = util::render(&scene, backend);
    let values = film.pixels.iter().map(|p| p.mean()[0]).collect();
    (scene, values)
}

/// `∫∫ g` over the unit pixel `(x, y)` by an `n × n` midpoint rule, `g` taking raster points.
fn pixel_average(x: u32, y: u32, n: u32, g: &impl Fn(f64, f64) -> f64) -> f64 {
    let mut s = 0.0;
    for j in 0..n {
        for i in 0..n {
            s += g(x as f64 + (i as f64 + 0.5) / n as f64, y as f64 + (j as f64 + 0.5) / n as f64);
        }
    }
    s / (n * n) as f64
}

/// z-tests the region sums of `measured` against those of `truth` (per-pixel coverages, row by
/// row, `width` wide); `region(x, y)` gives a pixel's region or `None`; the whole image is one
/// more region. σ of a region's sum: `sqrt(Σ p(1 − p) / N)`; a region with σ = 0 (every
/// pixel certain) must match exactly. Panics naming the worst region.
pub(crate) fn assert_regions(
    what: &str,
    width: u32,
    measured: &[f64],
    truth: &[f64],
    regions: usize,
    region: impl Fn(u32, u32) -> Option<usize>,
) {
    let mut sums = vec![(0.0f64, 0.0f64, 0.0f64); regions + 1];
    for (i, (&m, &p)) in measured.iter().zip(truth).enumerate() {
        let (x, y) = (i as u32 % width, i as u32 / width);
        let v = p * (1.0 - p) / COVERAGE_SPP as f64;
        for r in region(x, y).into_iter().chain([regions]) {
            sums[r].0 += m;
            sums[r].1 += p;
            sums[r].2 += v;
        }
    }
    let z_max = normal_quantile(1.0 - sidak_alpha(0.01, regions + 1) / 2.0);
    let mut worst = (0.0f64, 0);
    for (r, &(m, p, v)) in sums.iter().enumerate() {
        if v == 0.0 {
            // Every pixel fully covered or fully empty over the whole shutter: exact.
            assert!((m - p).abs() < 1e-9, "{what}: region {r} is certain ({p}) but measures {m}");
            continue;
        }
        let z = (m - p) / v.sqrt();
        if z.abs() > worst.0.abs() {
            worst = (z, r);
        }
    }
    let (z, r) = worst;
    let (m, p, v) = sums[r];
    let name = if r == regions { "the whole image".to_string() } else { format!("region {r}") };
    eprintln!(
        "{what}: worst region {name}: {m:.3} vs {p:.3} (σ {:.3}, z = {z:.2}, limit {z_max:.2})",
        v.sqrt()
    );
    assert!(
        z.abs() < z_max,
        "{what}: {name}: measured {m:.4}, analytic {p:.4}, σ {:.4}, z = {z:.2}",
        v.sqrt()
    );
}

/// An orthographic view of z = 0, one world unit per pixel (raster `(x, y)` is world
/// `(x − w/2, h/2 − y)`), box filter, an emissive material `white` of radiance 1.
fn ortho_coverage_header(w: u32, h: u32) -> String {
    format!(
        "[camera]\ntype = \"orthographic\"\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nheight = {h}\n\
         [film]\nresolution = [{w}, {h}]\nfilter = {{ type = \"box\" }}\n\
         [render]\nmax_depth = 1\nshutter = [0, 1]\n\
         [materials.white]\nalbedo = [0, 0, 0]\nemission = [1, 1, 1]\n"
    )
}

/// Measure of `[a0, a1] ∩ [b0, b1]`.
fn overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    (a1.min(b1) - a0.max(b0)).max(0.0)
}

/// The fraction of the rotation `θ ∈ [0, sweep]` during which world point `(px, py)` is on a
/// bar `|u| ≤ half_len`, `|v| ≤ half_wid` (its axes `u` at angle θ, `v` across) centred on the
/// origin. In closed form: at radius r and angle φ the bar covers the point when ψ = φ − θ
/// satisfies |sin ψ| ≤ w/r and |cos ψ| ≤ L/r, i.e. |ψ| or |ψ − π| in [acos(min(1, L/r)),
/// asin(min(1, w/r))]; the answer is the measure of those θ over the sweep (for w ≪ r ≤ L
/// and φ inside the sweep, the swept-angle fraction 2·asin(w/r)/sweep).
fn bar_time_fraction(px: f64, py: f64, half_len: f64, half_wid: f64, sweep: f64) -> f64 {
    use std::f64::consts::PI;
    let r = px.hypot(py);
    let phi = py.atan2(px);
    let lo = if r <= half_len { 0.0 } else { (half_len / r).acos() };
    let hi = if r <= half_wid { PI / 2.0 } else { (half_wid / r).asin() };
    if lo >= hi {
        return 0.0;
    }
    let mut covered = 0.0;
    for centre in [0.0, PI] {
        for (a, b) in [(centre + lo, centre + hi), (centre - hi, centre - lo)] {
            // θ = φ − ψ for ψ ∈ [a, b], every turn.
            for k in -2..=2 {
                let s = 2.0 * PI * k as f64;
                covered += overlap(phi - b + s, phi - a + s, 0.0, sweep);
            }
        }
    }
    covered / sweep
}

backend_test!(rotating_bar_covers_the_swept_angle_fraction_over_the_shutter, |backend| {
    // A 40 × 4 bar spinning 120° about the view axis (quaternion keys) over the open shutter
    // [0, 1]. Regions: twelve 30° sectors of the ring 6 ≤ r < 18 px, where the bar's sweep
    // shows as coverage 2·asin(2/r)/(2π/3) inside the swept sectors and 0 outside.
    let (w, h) = (48u32, 48u32);
    let (half_len, half_wid, degrees) = (20.0, 2.0, 120.0f64);
    let text = ortho_coverage_header(w, h)
        + &format!(
            "[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\n\
             vertices = [[-{half_len}, -{half_wid}, 0], [{half_len}, -{half_wid}, 0], [{half_len}, {half_wid}, 0], [-{half_len}, {half_wid}, 0]]\n\
             motion = {{ interpolation = \"quaternion\", keys = [{{ }}, {{ rotate = {{ axis = [0, 0, 1], degrees = {degrees} }} }}] }}\n"
        );
    let (_, measured) = coverage_image(&text, backend);
    let world = |x: f64, y: f64| (x - w as f64 / 2.0, h as f64 / 2.0 - y);
    let g = |x: f64, y: f64| {
        let (px, py) = world(x, y);
        bar_time_fraction(px, py, half_len, half_wid, degrees.to_radians())
    };
    let truth: Vec<f64> = (0..w * h).map(|i| pixel_average(i % w, i / w, 32, &g)).collect();
    assert_regions("rotating bar", w, &measured, &truth, 12, |x, y| {
        let (px, py) = world(x as f64 + 0.5, y as f64 + 0.5);
        let r = px.hypot(py);
        let phi = py.atan2(px).rem_euclid(std::f64::consts::TAU);
        (6.0..18.0).contains(&r).then(|| ((phi.to_degrees() / 30.0) as usize).min(11))
    });
});

/// `∫₀ᵘ clamp(s, 0, 1) ds`.
pub(crate) fn ramp_integral(u: f64) -> f64 {
    if u <= 0.0 {
        0.0
    } else if u <= 1.0 {
        u * u / 2.0
    } else {
        u - 0.5
    }
}

backend_test!(camera_pan_blurs_a_static_edge_into_a_linear_ramp, |backend| {
    // A pinhole camera (fov 40°, 64 × 16 px) translating by D = 3.5 along +x over the shutter,
    // looking down −z at an emissive half-plane x ≥ 1.8 at depth d = 4. A point at depth d and
    // offset Δ from the eye projects to raster x = w/2 + Δ·h/(2d·tan 20°), so the edge moves
    // linearly from e₀ = w/2 + 1.8k to e₁ = e₀ − D·k (k = h/(2d·tan 20°) px per unit): the
    // time-averaged edge is a linear ramp of width W = D·k = 19.2 px, and column x's coverage
    // is the mean over e ∈ [e₁, e₀] of clamp(x + 1 − e, 0, 1) = (H(x+1−e₁) − H(x+1−e₀))/W,
    // H(u) = ∫₀ᵘ clamp. Regions: the 64 columns.
    let (w, h) = (64u32, 16u32);
    let (dist, depth, edge, fov) = (3.5f64, 4.0f64, 1.8f64, 40.0f64);
    let text = format!(
        "[camera]\nfov = {fov}\nkeys = [{{ time = 0, from = [0, 0, 0], to = [0, 0, -1] }}, \
         {{ time = 1, from = [{dist}, 0, 0], to = [{dist}, 0, -1] }}]\n\
         [film]\nresolution = [{w}, {h}]\nfilter = {{ type = \"box\" }}\n\
         [render]\nmax_depth = 1\nshutter = [0, 1]\n\
         [materials.white]\nalbedo = [0, 0, 0]\nemission = [1, 1, 1]\n\
         [[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\n\
         vertices = [[{edge}, -50, -{depth}], [100, -50, -{depth}], [100, 50, -{depth}], [{edge}, 50, -{depth}]]\n"
    );
    let (_, measured) = coverage_image(&text, backend);
    let k = h as f64 / (2.0 * depth * (fov / 2.0).to_radians().tan());
    let (e0, width) = (w as f64 / 2.0 + edge * k, dist * k);
    let e1 = e0 - width;
    let column = |x: u32| (ramp_integral(x as f64 + 1.0 - e1) - ramp_integral(x as f64 + 1.0 - e0)) / width;
    let truth: Vec<f64> = (0..w * h).map(|i| column(i % w)).collect();
    assert_regions("camera pan", w, &measured, &truth, w as usize, |x, _| Some(x as usize));
});

backend_test!(vertex_velocity_stretch_matches_the_time_integrated_coverage, |backend| {
    // A 16 × 24 quad (world x ∈ [−20, −4], y ∈ [−12, 12]) whose top-right corner alone moves
    // at velocity (20, 0, 0): the triangle (−4, −12), (−4 + 20t, 12), (−4, 12) stretches out of
    // the right edge. A point right of x₁ = −4 at height s = y + 12 is covered once
    // 20t·s/24 ≥ x − x₁, so for a fraction clamp(1 − 24(x − x₁)/(20 s), 0, 1) of the shutter;
    // the time-averaged area is 16·24 + 20·24/4 = 504 px². Regions: the 48 columns.
    let (w, h) = (48u32, 32u32);
    let (x0, x1, y0, b, v) = (-20.0, -4.0, -12.0, 24.0, 20.0f64);
    let text = ortho_coverage_header(w, h)
        + &format!(
            "[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\n\
             vertices = [[{x0}, {y0}, 0], [{x1}, {y0}, 0], [{x1}, {}, 0], [{x0}, {}, 0]]\n\
             velocity = [[0, 0, 0], [0, 0, 0], [{v}, 0, 0], [0, 0, 0]]\n",
            y0 + b,
            y0 + b
        );
    let (_, measured) = coverage_image(&text, backend);
    let g = |x: f64, y: f64| {
        let (px, py) = (x - w as f64 / 2.0, h as f64 / 2.0 - y);
        let s = py - y0;
        if !(0.0..=b).contains(&s) || px < x0 {
            0.0
        } else if px <= x1 {
            1.0
        } else {
            (1.0 - b * (px - x1) / (v * s)).clamp(0.0, 1.0)
        }
    };
    let truth: Vec<f64> = (0..w * h).map(|i| pixel_average(i % w, i / w, 32, &g)).collect();
    let area: f64 = truth.iter().sum();
    assert!((area - ((x1 - x0) * b + v * b / 4.0)).abs() < 0.05, "quadrature area {area} vs 504");
    assert_regions("vertex velocity", w, &measured, &truth, w as usize, |x, _| Some(x as usize));
});
