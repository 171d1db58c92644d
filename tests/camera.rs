//! The camera domains (issue 5): pixel filters (coverage of an edge, χ² of each filter's
//! sampling routine, unbiased signed weights), depth of field (blur-disk diameter against the
//! thin-lens circle of confusion, in-focus sharpness), motion blur (coverage of a translating
//! square with keys at non-uniform times, quaternion vs matrix spin at the image level, time
//! ranges), stratification of the camera dimensions, and Embree/obvhs agreement on the new
//! scenes. Fixed seeds; tolerances are 4 standard errors unless stated.

use glam::{DVec2, UVec2, Vec2};
use strata::accel::Backend;
use strata::camera::Camera;
use strata::compare::{compare_paired, DEFAULT_TOLERANCE_PERCENT};
use strata::film::{Film, Filter, FilterKind};
use strata::sampling::{IndependentSampler, Sampler, SamplerType};
use strata::scene::{self, LoadedScene};
use strata::stats::{sidak_alpha, ChiSquareTest, Domain};

use crate::util;

/// Renders `scene` on `backend` with `spp`, `seed` and `sampler` (its other settings as loaded).
fn render_with(scene: &LoadedScene, backend: Backend, spp: u32, seed: u64, sampler: SamplerType) -> Film {
    let mut s = scene.clone();
    s.settings.film.spp = spp;
    s.settings.film.seed = seed;
    s.settings.film.sampler = sampler;
    util::render(&s, backend)
}

fn parse(text: &str) -> LoadedScene {
    util::parse(text)
}

/// Mean of channel 0 and its standard error at pixel `(x, y)`.
fn px(film: &Film, x: u32, y: u32) -> (f64, f64) {
    let p = film.pixel(x, y);
    (p.mean()[0], p.mean_variance()[0].sqrt())
}

/// Asserts `value` is within 4 standard errors of `truth` (exactly equal when the error is 0).
fn within_4_sigma(what: &str, (value, err): (f64, f64), truth: f64) {
    let tol = 4.0 * err + 1e-6;
    assert!((value - truth).abs() <= tol, "{what}: {value} vs {truth} (stderr {err})");
}

/// `∫₀¹ g(s) ds` by the midpoint rule with `n` points.
fn integrate(n: usize, g: impl Fn(f64) -> f64) -> f64 {
    (0..n).map(|i| g((i as f64 + 0.5) / n as f64)).sum::<f64>() / n as f64
}

/// Length of the overlap of `[a0, a1]` and `[b0, b1]`.
fn overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    (a1.min(b1) - a0.max(b0)).max(0.0)
}

// -------------------------------------------------------------------------------------------
// Anti-aliasing

/// An orthographic view of the plane z = 0 with one world unit per pixel: raster `(x, y)` is
/// world `(x − w/2, h/2 − y)`. Emitters have radiance 1 and nothing else is lit.
fn ortho_header(w: u32, h: u32, extra_film: &str) -> String {
    format!(
        r#"
        [camera]
        type = "orthographic"
        from = [0, 0, 5]
        to = [0, 0, 0]
        height = {h}
        [film]
        resolution = [{w}, {h}]
        sampler = "independent"
        {extra_film}
        [render]
        max_depth = 1
        [materials.white]
        albedo = [0, 0, 0]
        emission = [1, 1, 1]
        "#
    )
}

/// A quad given by raster-space corners (converted to world, counter-clockwise seen from +z).
fn raster_quad(w: u32, h: u32, corners: [(f64, f64); 4], extra: &str) -> String {
    let c = corners.map(|(x, y)| format!("[{}, {}, 0]", x - w as f64 / 2.0, h as f64 / 2.0 - y));
    format!(
        "[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\nvertices = [{}, {}, {}, {}]\n{extra}\n",
        c[0], c[1], c[2], c[3]
    )
}

backend_test!(aa_edge_pixels_equal_the_covered_area, |backend| {
    // White to the right of the slanted edge x = 3.3 + 0.15·y (raster), black to the left.
    let (w, h) = (8, 8);
    let edge = |y: f64| 3.3 + 0.15 * y;
    // Corners at y = −1 and y = 9 (bottom-left, bottom-right, top-right, top-left in world).
    let quad = raster_quad(w, h, [(edge(9.0), 9.0), (20.0, 9.0), (20.0, -1.0), (edge(-1.0), -1.0)], "");
    let scene = parse(&(ortho_header(w, h, "filter = { type = \"box\" }") + &quad));
    let film = render_with(&scene, backend, 256, 3, SamplerType::Independent);
    for y in 0..h {
        for x in 0..w {
            let covered = integrate(20_000, |s| {
                let yy = y as f64 + s;
                overlap(x as f64, x as f64 + 1.0, edge(yy), 1e9)
            });
            within_4_sigma(&format!("pixel ({x}, {y})"), px(&film, x, y), covered);
        }
    }
});

/// The filters the χ² tests cover, with their radii.
fn filters() -> Vec<(&'static str, Filter)> {
    vec![
        ("box", Filter::new(FilterKind::Box, 0.5).unwrap()),
        ("tent", Filter::new(FilterKind::Tent, 1.0).unwrap()),
        ("gaussian", Filter::new(FilterKind::Gaussian { sigma: 0.5 }, 1.5).unwrap()),
        ("mitchell", Filter::new(FilterKind::Mitchell { b: 1.0 / 3.0, c: 1.0 / 3.0 }, 2.0).unwrap()),
        ("blackman-harris", Filter::new(FilterKind::BlackmanHarris, 2.0).unwrap()),
    ]
}

/// `∫|f₁|` and `∫f₁` over `[−r, r]` by a fine midpoint rule, independent of the filter's table.
fn filter_integrals_1d(f: &Filter) -> (f64, f64) {
    let r = f.radius as f64;
    let n = 200_000;
    let (mut abs, mut signed) = (0.0, 0.0);
    for i in 0..n {
        let x = -r + 2.0 * r * (i as f64 + 0.5) / n as f64;
        let v = f.eval_1d(x as f32) as f64;
        abs += v.abs();
        signed += v;
    }
    let dx = 2.0 * r / n as f64;
    (abs * dx, signed * dx)
}

/// Seeds of the 2D χ² test: the first 20 seeds, 0..20, fixed before any result was seen.
const FILTER_CHI2_SEEDS: std::ops::Range<u64> = 0..20;

/// The 2D χ² test of every filter over 20 consecutive seeds, with the Šidák correction across
/// all 100 tests (family-wise α = 0.01, per test 1.0·10⁻⁴). The uniform `u` come from PCG64
/// (`rand_pcg`, seeded with the seed): this tests the filter's warp, not Strata's sampler.
///
/// History: a single-seed version failed at seeds 17 and 19 (p = 2·10⁻⁴, 8·10⁻⁴) and had its
/// seed moved. The cause was the χ² helper, not the filters: it tested cells expecting 1–5
/// samples individually (it only pooled until the pool held 5), and the Gaussian and
/// Blackman–Harris rims hold about a hundred such cells, whose `(o − e)²/e` has a much heavier
/// tail than χ²₁ (seed 19: χ² 1070 with them, 865 without). `src/stats/chi2.rs` now pools every
/// cell expecting < 5, as Mitsuba does. The filters themselves were right: at 4·10⁶ samples
/// (20× the power) every filter passes with uniform p-values.
#[test]
fn filter_sampling_matches_abs_filter_chi_square() {
    use rand::{Rng, SeedableRng};
    let all = filters();
    let alpha = sidak_alpha(0.01, all.len() * FILTER_CHI2_SEEDS.count());
    for (name, f) in all {
        let r = f.radius as f64;
        let (abs, _) = filter_integrals_1d(&f);
        let norm = abs * abs;
        for seed in FILTER_CHI2_SEEDS {
            let mut t =
                ChiSquareTest::new(Domain::Plane { min: DVec2::splat(-r), max: DVec2::splat(r) }, 31, 31);
            let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
            for _ in 0..200_000 {
                let u = Vec2::new(rng.random::<f32>(), rng.random::<f32>());
                t.add_point(f.sample(u).offset.as_dvec2());
            }
            let outcome = t.run_planar(|p| (f.eval(p.as_vec2()) as f64).abs() / norm, alpha);
            println!("{name}, seed {seed}: {outcome}");
            assert!(outcome.passed(), "{name}, seed {seed}: {outcome}");
            assert!(
                (outcome.pdf_integral - 1.0).abs() < 3e-3,
                "{name}: |f|/∫|f| integrates to {}",
                outcome.pdf_integral
            );
        }
        // The sampler's own pdf agrees with |f|/∫|f|.
        for p in [Vec2::ZERO, Vec2::new(0.3, -0.2), Vec2::new(0.9 * f.radius, 0.1)] {
            let want = (f.eval(p) as f64).abs() / norm;
            assert!((f.pdf(p) as f64 - want).abs() <= 1e-3 * want + 1e-6, "{name}: pdf at {p}");
        }
    }
}

/// The 1D marginal of each filter's sampling routine (2·10⁶ samples, 50 bins) against
/// `|f₁|/∫|f₁|`: a finer check of the tables than the 2D test can afford.
#[test]
fn filter_marginals_match_abs_filter_chi_square() {
    for (name, f) in filters() {
        let r = f.radius as f64;
        let bins = 50;
        let mut h = vec![0f64; bins];
        let n = 2_000_000u32;
        // Seed 5, fixed when the test was written (it has never failed).
        let mut s = IndependentSampler::new(1, 5);
        for i in 0..n {
            s.start_pixel_sample(UVec2::ZERO, i);
            let fs = f.sample(Vec2::new(s.next_1d(), 0.5));
            let b = (((fs.offset.x as f64 + r) / (2.0 * r)) * bins as f64) as usize;
            h[b.min(bins - 1)] += 1.0;
        }
        let (abs, _) = filter_integrals_1d(&f);
        let mut chi = 0.0;
        for (b, c) in h.iter().enumerate() {
            let a = -r + 2.0 * r * b as f64 / bins as f64;
            let m = 2000;
            let mut e = 0.0;
            for k in 0..m {
                let x = a + 2.0 * r / bins as f64 * (k as f64 + 0.5) / m as f64;
                e += (f.eval_1d(x as f32) as f64).abs();
            }
            e *= 2.0 * r / bins as f64 / m as f64 / abs * n as f64;
            chi += (c - e).powi(2) / e;
        }
        // 49 degrees of freedom; the 0.01 / 5 (Šidák) critical value is about 80.
        let p = strata::stats::chi_square_sf(chi, (bins - 1) as f64);
        println!("{name}: 1D χ² = {chi:.1}, dof {}, p = {p:.4}", bins - 1);
        assert!(p > sidak_alpha(0.01, 5), "{name}: 1D χ² = {chi}, p = {p}");
    }
}

#[test]
fn filter_weights_give_an_unbiased_filtered_value() {
    // With g(p) = 1 + p.x + p.x²·p.y² (not symmetric in sign), the weighted mean of g over the
    // filter samples estimates ∫f·g / ∫f (Mitchell's negative lobes included).
    let g = |p: Vec2| 1.0 + p.x as f64 + (p.x * p.x * p.y * p.y) as f64;
    for (name, f) in filters() {
        let r = f.radius as f64;
        let n = 1500;
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            for j in 0..n {
                let p = Vec2::new(
                    (-r + 2.0 * r * (i as f64 + 0.5) / n as f64) as f32,
                    (-r + 2.0 * r * (j as f64 + 0.5) / n as f64) as f32,
                );
                num += f.eval(p) as f64 * g(p);
                den += f.eval(p) as f64;
            }
        }
        let truth = num / den;
        let mut s = IndependentSampler::new(1, 23);
        let mut est = strata::sampling::Estimator::<f64>::new();
        for i in 0..200_000 {
            s.start_pixel_sample(UVec2::ZERO, i);
            let fs = f.sample(s.next_2d());
            est.add(fs.weight as f64 * g(fs.offset));
        }
        let z = (est.mean() - truth) / est.std_error();
        println!("{name}: {:.5} vs {truth:.5} (z = {z:.2})", est.mean());
        assert!(z.abs() < 4.0, "{name}: {} vs {truth}, z = {z}", est.mean());
    }
}

// -------------------------------------------------------------------------------------------
// Depth of field

/// A 0.3 × 0.3 emissive square at depth `z` seen by a thin lens (fov 30°, 96 × 96 pixels)
/// focused at distance 4, aperture radius 0.5, `blades` (0 = round).
fn dof_scene(z: f64, blades: u32) -> LoadedScene {
    let s = 0.15;
    parse(&format!(
        r#"
        [camera]
        type = "thin_lens"
        from = [0, 0, 0]
        to = [0, 0, -1]
        fov = 30
        aperture_radius = 0.5
        focus_distance = 4
        blades = {blades}
        blade_rotation = 10
        [film]
        resolution = [96, 96]
        sampler = "sobol"
        filter = {{ type = "box" }}
        [render]
        max_depth = 1
        [materials.white]
        albedo = [0, 0, 0]
        emission = [1, 1, 1]
        [[shapes]]
        type = "quad"
        material = "white"
        vertices = [[-{s}, -{s}, -{z}], [{s}, -{s}, -{z}], [{s}, {s}, -{z}], [-{s}, {s}, -{z}]]
        "#
    ))
}

/// The blur diameter measured from an image of a flat emitter parallel to the lens: the
/// defocused image is the sharp image convolved with the aperture's shape scaled to the
/// circle of confusion, so its total energy `E` over the plateau value `I₀` in the middle is the
/// aperture image's area; `unit_area` is the area of the aperture shape of diameter 1.
fn measured_blur_diameter(film: &Film, plateau_radius: f64, unit_area: f64) -> f64 {
    let (mut total, mut plateau, mut count) = (0.0, 0.0, 0);
    for y in 0..film.height {
        for x in 0..film.width {
            let v = film.pixel(x, y).mean()[0];
            total += v;
            let d = DVec2::new(x as f64 + 0.5 - 48.0, y as f64 + 0.5 - 48.0).length();
            if d < plateau_radius {
                plateau += v;
                count += 1;
            }
        }
    }
    (total / (plateau / count as f64) / unit_area).sqrt()
}

#[test]
fn dof_blur_disk_matches_the_circle_of_confusion() {
    for (blades, unit_area, plateau) in
        [(0u32, std::f64::consts::PI / 4.0, 5.0), (6, 3.0 * 3f64.sqrt() / 8.0, 4.0)]
    {
        let scene = dof_scene(8.0, blades);
        let Camera::ThinLens(lens) = &scene.world.camera else { panic!("not a thin lens") };
        // c = 2R·|z − d|/z · h / (2 d tan(fov/2)).
        let formula = 2.0 * 0.5 * (8.0 - 4.0) / 8.0 * 96.0 / (2.0 * 4.0 * (15f64).to_radians().tan());
        assert!((lens.circle_of_confusion(8.0) as f64 - formula).abs() < 1e-3);
        let film = render_with(&scene, Backend::Embree, 256, 5, SamplerType::Sobol);
        let d = measured_blur_diameter(&film, plateau, unit_area);
        println!("blades {blades}: blur diameter {d:.3} px, thin-lens CoC {formula:.3} px");
        assert!((d - formula).abs() < 1.0, "blades {blades}: {d} vs {formula}");
    }
}

#[test]
fn dof_in_focus_geometry_stays_sharp() {
    // The square at the focus distance: every film point maps to the same point of the plane of
    // focus whatever the lens sample, so pixels fully inside are exactly 1 and pixels fully
    // outside exactly 0 (with the box filter), as with a pinhole.
    let scene = dof_scene(4.0, 0);
    let film = render_with(&scene, Backend::Embree, 64, 5, SamplerType::Sobol);
    let px_per_unit = 96.0 / (2.0 * 4.0 * (15f64).to_radians().tan());
    let (lo, hi) = (48.0 - 0.15 * px_per_unit, 48.0 + 0.15 * px_per_unit);
    let mut edge_pixels = 0;
    for y in 0..96 {
        for x in 0..96 {
            let cover = overlap(x as f64, x as f64 + 1.0, lo, hi) * overlap(y as f64, y as f64 + 1.0, lo, hi);
            let v = film.pixel(x, y).mean()[0];
            if cover >= 1.0 - 1e-3 {
                assert!((v - 1.0).abs() < 1e-6, "inside pixel ({x}, {y}) = {v}");
            } else if cover <= 1e-3 {
                assert!(v.abs() < 1e-6, "outside pixel ({x}, {y}) = {v}");
            } else {
                edge_pixels += 1;
                assert!((v - cover).abs() < 0.1, "edge pixel ({x}, {y}) = {v}, covers {cover}");
            }
        }
    }
    assert!(edge_pixels > 0 && edge_pixels <= 4 * 15, "{edge_pixels} edge pixels");
}

// -------------------------------------------------------------------------------------------
// Motion blur

backend_test!(motion_coverage_of_a_translating_square_matches_the_analytic_fraction, |backend| {
    // A 4 × 4 pixel square keyed at non-uniform times: left edge at x = 2 (t = 0), 4 (t = 0.25),
    // 14 (t = 1), linear in between. A static square at the bottom exists only in [0.3, 0.8).
    let (w, h) = (24, 12);
    let keys = [(0.0, 2.0), (0.25, 4.0), (1.0, 14.0)];
    let x_at = |t: f64| {
        let i = if t < 0.25 { 0 } else { 1 };
        let (t0, x0) = keys[i];
        let (t1, x1) = keys[i + 1];
        x0 + (x1 - x0) * (t - t0) / (t1 - t0)
    };
    let motion = format!(
        "motion = {{ keys = [{}] }}",
        keys.iter()
            .map(|(t, x)| format!("{{ time = {t}, translate = [{x}, 0, 0] }}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    // The square's rest position: x ∈ [0, 4], y ∈ [1, 5] (raster).
    let moving = raster_quad(w, h, [(0.0, 5.0), (4.0, 5.0), (4.0, 1.0), (0.0, 1.0)], &motion);
    let partial =
        raster_quad(w, h, [(2.0, 11.0), (22.0, 11.0), (22.0, 8.0), (2.0, 8.0)], "time_range = [0.3, 0.8]");
    let scene = parse(&(ortho_header(w, h, "filter = { type = \"box\" }") + &moving + &partial));
    let film = render_with(&scene, backend, 256, 11, SamplerType::Independent);
    for y in 0..h {
        for x in 0..w {
            let vertical = overlap(y as f64, y as f64 + 1.0, 1.0, 5.0);
            let coverage = vertical
                * integrate(100_000, |t| {
                    let a = x_at(t);
                    overlap(x as f64, x as f64 + 1.0, a, a + 4.0)
                });
            let partial = if (8..11).contains(&y) && (2..22).contains(&x) { 0.5 } else { 0.0 };
            within_4_sigma(&format!("pixel ({x}, {y})"), px(&film, x, y), coverage + partial);
        }
    }
});

/// A 16 × 2 emissive bar spinning 90° about the view axis over the shutter, seen at t = 0.5
/// only (shutter [0.5, 0.5]); returns the bar's length from the image (√(12·variance) along
/// the 45° diagonal) and its area.
fn bar_at_half_time(backend: Backend, interpolation: &str) -> (f64, f64) {
    let (w, h) = (32, 32);
    let bar = format!(
        r#"
        [[shapes]]
        type = "quad"
        material = "white"
        vertices = [[-8, -1, 0], [8, -1, 0], [8, 1, 0], [-8, 1, 0]]
        motion = {{ interpolation = "{interpolation}", keys = [{{ }}, {{ rotate = {{ axis = [0, 0, 1], degrees = 90 }} }}] }}
        "#
    );
    let mut text = ortho_header(w, h, "filter = { type = \"box\" }") + &bar;
    text = text.replace("max_depth = 1", "max_depth = 1\nshutter = [0.5, 0.5]");
    let scene = parse(&text);
    let film = render_with(&scene, backend, 64, 2, SamplerType::Sobol);
    let axis = DVec2::new(1.0, -1.0).normalize(); // raster y points down
    let (mut m0, mut m1, mut m2) = (0.0, 0.0, 0.0);
    for y in 0..h {
        for x in 0..w {
            let v = film.pixel(x, y).mean()[0];
            let s = DVec2::new(x as f64 + 0.5 - 16.0, y as f64 + 0.5 - 16.0).dot(axis);
            m0 += v;
            m1 += v * s;
            m2 += v * s * s;
        }
    }
    let var = m2 / m0 - (m1 / m0).powi(2);
    ((12.0 * var).sqrt(), m0)
}

backend_test!(spinning_bar_image_quaternion_keeps_length_matrix_shrinks, |backend| {
    let (lq, aq) = bar_at_half_time(backend, "quaternion");
    let (lm, am) = bar_at_half_time(backend, "matrix");
    println!("quaternion: length {lq:.3}, area {aq:.2}; matrix: length {lm:.3}, area {am:.2}");
    // At 45° the bar is full length 16 (area 32) with slerp; (R0 + R90)/2 = R45/√2 shrinks it to
    // 16/√2 (area 16). The pixel grid adds about 1/12 px² to the variance.
    assert!((lq - 16.0).abs() < 0.3, "quaternion length {lq}");
    assert!((lm - 16.0 / 2f64.sqrt()).abs() < 0.3, "matrix length {lm}");
    assert!((aq - 32.0).abs() < 0.5 && (am - 16.0).abs() < 0.5, "areas {aq} {am}");
});

// -------------------------------------------------------------------------------------------
// Stratification of the camera dimensions

/// Relative mean squared error `mean((x − r)² / (r² + 0.01))` of `film` against `reference`
/// (all channels; Rousselle et al. 2011), which no handful of very bright pixels dominates.
fn rel_mse(film: &Film, reference: &Film) -> f64 {
    let mut sum = 0.0;
    for (a, b) in film.pixels.iter().zip(&reference.pixels) {
        for c in 0..3 {
            sum += (a.mean()[c] - b.mean()[c]).powi(2) / (b.mean()[c].powi(2) + 0.01);
        }
    }
    sum / (3 * film.pixels.len()) as f64
}

/// RMSE of `film` against `reference` (all channels).
fn rmse(film: &Film, reference: &Film) -> f64 {
    let mut sq = 0.0;
    for (a, b) in film.pixels.iter().zip(&reference.pixels) {
        for c in 0..3 {
            sq += (a.mean()[c] - b.mean()[c]).powi(2);
        }
    }
    (sq / (3 * film.pixels.len()) as f64).sqrt()
}

/// The (RMSE, relative MSE) of independent, stratified and Sobol sampling at `spp` against a
/// 1024-spp Sobol reference, on scene `name` reduced to `w × h` pixels and direct lighting (max
/// depth 2). `edit` rewrites the scene text first.
pub fn stratification_errors(
    name: &str,
    w: u32,
    h: u32,
    spp: u32,
    edit: &dyn Fn(String) -> String,
) -> [(f64, f64); 3] {
    let path = util::scene_path(name);
    let text = edit(std::fs::read_to_string(&path).unwrap());
    let mut scene = scene::parse(&text, &path, path.parent().unwrap()).unwrap();
    scene.set_resolution(w, h);
    scene.settings.max_depth = 2;
    let reference = render_with(&scene, Backend::Embree, 1024, 99, SamplerType::Sobol);
    [SamplerType::Independent, SamplerType::Stratified, SamplerType::Sobol].map(|s| {
        let film = render_with(&scene, Backend::Embree, spp, 1, s);
        (rmse(&film, &reference), rel_mse(&film, &reference))
    })
}

/// The (RMSE, relative MSE) of independent, stratified and Sobol sampling at `spp` and each of
/// `seeds` against one 1024-spp Sobol reference (seed 99), on scene `name` as shipped except
/// for its resolution, `w × h`.
fn stratification_errors_as_shipped(
    name: &str,
    w: u32,
    h: u32,
    spp: u32,
    seeds: &[u64],
) -> Vec<[(f64, f64); 3]> {
    let mut scene = util::load(name);
    scene.set_resolution(w, h);
    let reference = render_with(&scene, Backend::Embree, 1024, 99, SamplerType::Sobol);
    seeds
        .iter()
        .map(|&seed| {
            [SamplerType::Independent, SamplerType::Stratified, SamplerType::Sobol].map(|s| {
                let film = render_with(&scene, Backend::Embree, spp, seed, s);
                (rmse(&film, &reference), rel_mse(&film, &reference))
            })
        })
        .collect()
}

#[test]
fn stratified_camera_dimensions_on_the_dof_scene_as_shipped() {
    // The DOF scene as shipped (lamps on, max depth 4, its Gaussian filter) at 64 × 36, 32 spp.
    // Its error is dominated by the out-of-focus lamps, on which stratification gains little
    // (see the test below), and one image's RMSE ratio spreads widely (measured per seed: 0.62
    // to 1.46 for stratified), so the claim is pooled over seeds 1..=6 (fixed before any was
    // run): stratified and Sobol sampling are not significantly worse than independent,
    // ratio > 1 − 4 standard errors (delta method over the seeds).
    let seeds = [1, 2, 3, 4, 5, 6];
    let errors = stratification_errors_as_shipped("dof", 64, 36, 32, &seeds);
    for (k, what) in [(1, "stratified"), (2, "sobol")] {
        let pairs: Vec<(f64, f64)> = errors.iter().map(|e| (e[0].0.powi(2), e[k].0.powi(2))).collect();
        let (q, se_q) = util::pooled_ratio(&pairs);
        let (r, se) = (q.sqrt(), se_q / (2.0 * q.sqrt()));
        println!(
            "dof as shipped: pooled RMSE ratio independent/{what} {r:.3} ± {se:.3} over {} seeds",
            seeds.len()
        );
        assert!(r > 1.0 - 4.0 * se, "{what}: pooled ratio {r} ± {se}: worse than independent sampling");
    }
}

/// The DOF scene without its four background lamps (see the test below).
pub fn lamps_off(text: String) -> String {
    text.replace("emission = [90, 68, 40]", "emission = [0, 0, 0]")
}

#[test]
fn stratified_camera_dimensions_beat_independent_sampling() {
    // 64 × 36 pixels, 32 spp. The DOF scene is measured with its lamps off: seen out of focus,
    // a lamp is a small bright spot in the 4D pixel × lens domain, an indicator function on
    // which stratification gains almost nothing and whose variance then dominates every error
    // figure (measured with the lamps on: relMSE ratio 1.0–1.5 depending on the sample count).
    let same = |t: String| t;
    let cases: [(&str, &dyn Fn(String) -> String); 2] = [("dof", &lamps_off), ("motion-blur", &same)];
    for (name, edit) in cases {
        let [ind, strat, sob] = stratification_errors(name, 64, 36, 32, edit);
        println!(
            "{name}: RMSE independent {:.5}, stratified {:.5}, sobol {:.5} (ratios {:.2}, {:.2}); \
             relMSE {:.5}, {:.5}, {:.5} (ratios {:.2}, {:.2})",
            ind.0,
            strat.0,
            sob.0,
            ind.0 / strat.0,
            ind.0 / sob.0,
            ind.1,
            strat.1,
            sob.1,
            ind.1 / strat.1,
            ind.1 / sob.1
        );
        // The RMSE of one image is itself noisy (a few per cent here); 1.2 is far outside it.
        assert!(ind.0 / sob.0 > 1.2 && ind.0 / strat.0 > 1.2, "{name}: {ind:?} {strat:?} {sob:?}");
    }
}

// -------------------------------------------------------------------------------------------
// Scenes: parse, and Embree/obvhs agreement

/// `strata ab` on a shipped scene at `spp`, seed 1: the paired comparison passes at the default
/// tolerance.
fn ab_passes(name: &str, file: &str, spp: u32) {
    let mut scene = scene::load(&util::root().join("scenes").join(name).join(file)).unwrap();
    (scene.settings.film.spp, scene.settings.film.seed) = (spp, 1);
    let p = util::paired_ab(&scene);
    let c = compare_paired(&p);
    let old = strata::compare::compare(&p.a, &p.b).differing_pixels_percent;
    eprintln!("{name}/{file}: {c:?} (the independent model: {old:.3}%)");
    assert!(c.differing_pixels_percent <= DEFAULT_TOLERANCE_PERCENT, "{name}/{file}: {c:?}");
}

#[test]
fn ab_dof() {
    ab_passes("dof", "scene.toml", 8);
    ab_passes("dof", "round.toml", 8);
}

#[test]
fn ab_aa_edges() {
    ab_passes("aa-edges", "scene.toml", 4);
    ab_passes("aa-edges", "box-1spp.toml", 1);
}

#[test]
fn motion_blur_scene_resamples_timed_keys_and_velocities() {
    use strata::geometry::{InstanceMotion, Placement};
    let scene = scene::load(&util::scene_path("motion-blur")).unwrap();
    let object = |name: &str| {
        let i = scene.world.object_named(name).unwrap() as usize;
        &scene.world.geometry.objects[i]
    };
    // Keys at t = 0, 0.2, 1 land on a 5-segment grid: 6 uniform steps.
    let Placement::Instance(m) = &object("cube keyed at non-uniform times").placement else {
        panic!("not quaternion motion")
    };
    assert!(matches!(**m, InstanceMotion::Quaternions(_)), "not quaternion motion");
    assert_eq!(m.steps(), 6);
    let quad = object("quad moving by vertex velocity");
    assert_eq!(scene.world.geometry.meshes.get(quad.mesh_id().unwrap()).to_mesh().steps(), 2);
    assert!(scene.world.camera.motion().is_moving());
}

/// `reads_lens_sample` is true exactly for the camera that uses its lens sample: the renderer
/// skips drawing it for the others, so a lens sample must never move their rays.
#[test]
fn only_cameras_with_an_aperture_read_the_lens_sample() {
    for (name, kind) in [("cornell-box", "pinhole"), ("aa-edges", "orthographic"), ("dof", "thin lens")] {
        let camera = &util::load(name).world.camera;
        let mut moved = false;
        for (i, film) in
            [Vec2::new(3.5, 7.25), Vec2::new(200.0, 10.0), Vec2::new(64.0, 120.5)].into_iter().enumerate()
        {
            let base = camera.generate_ray(film, Vec2::new(0.5, 0.5), 0.0);
            for lens in [Vec2::ZERO, Vec2::new(0.9, 0.1), Vec2::new(0.25, 0.75)] {
                let ray = camera.generate_ray(film, lens, 0.0);
                moved |= ray.o != base.o || ray.d != base.d;
            }
            assert!(
                camera.reads_lens_sample() || !moved,
                "{name} ({kind}), point {i}: the lens moved the ray"
            );
        }
        assert_eq!(moved, camera.reads_lens_sample(), "{name} ({kind})");
    }
}

#[test]
fn camera_keys_and_filters_are_validated() {
    let base = "[camera]\nfrom = [0, 0, 1]\nto = [0, 0, 0]\nfov = 40\n";
    let bad = [
        (base.replace("fov = 40", "fov = 40\naperture_radius = 0.1"), "camera.aperture_radius"),
        (base.replace("[camera]", "[camera]\ntype = \"thin_lens\"") + "blades = 2\naperture_radius = 0.1", "camera.blades"),
        (base.to_string() + "[film]\nfilter = { type = \"lanczos\" }", "film.filter.type"),
        (base.to_string() + "[film]\nfilter = { type = \"box\", radius = 0 }", "film.filter"),
        (
            "[camera]\nfov = 40\nkeys = [{ time = 0.5, from = [0, 0, 1], to = [0, 0, 0] }, { time = 0.2, from = [1, 0, 1], to = [0, 0, 0] }]".into(),
            "camera.keys",
        ),
    ];
    for (text, key) in bad {
        let e = util::try_parse(&text, "t.toml").unwrap_err().to_string();
        assert!(e.contains(key), "{text}\n→ {e}");
    }
}

/// Renders the documentation's preview pairs into `docs/img/` and prints their errors:
/// `cargo test --release --test tests camera::previews -- --ignored --nocapture`.
#[test]
#[ignore = "writes docs/img previews; run on demand"]
fn previews() {
    use strata::image_io::write_image;
    let out = util::root().join("docs/img");
    let jobs: [(&str, &str, &str, u32, u32); 7] = [
        ("dof", "scene.toml", "dof", 480, 270),
        ("dof", "round.toml", "dof-round", 480, 270),
        ("motion-blur", "scene.toml", "motion-blur", 320, 240),
        ("motion-blur", "scene.toml", "motion-blur-pair", 160, 120),
        ("aa-edges", "scene.toml", "aa-edges", 256, 256),
        ("aa-edges", "box-1spp.toml", "aa-edges-box-1spp", 256, 256),
        ("dof", "scene.toml", "dof-pair", 192, 108),
    ];
    for (name, file, stem, w, h) in jobs {
        let mut scene = scene::load(&util::root().join("scenes").join(name).join(file)).unwrap();
        scene.set_resolution(w, h);
        if stem.ends_with("-pair") {
            // Independent vs Sobol at 16 spp, errors against 1024 spp.
            let stem = stem.trim_end_matches("-pair");
            let reference = render_with(&scene, Backend::Embree, 1024, 99, SamplerType::Sobol);
            for (s, tag) in [(SamplerType::Independent, "independent"), (SamplerType::Sobol, "sobol")] {
                let film = render_with(&scene, Backend::Embree, 16, 1, s);
                println!("{stem} 16 spp {tag}: RMSE {:.5}", rmse(&film, &reference));
                write_image(&out.join(format!("{stem}-16spp-{tag}.png")), &film.to_image()).unwrap();
            }
            write_image(&out.join(format!("{stem}-1024spp.png")), &reference.to_image()).unwrap();
        } else {
            let film =
                render_with(&scene, Backend::Embree, scene.settings.film.spp, 0, scene.settings.film.sampler);
            write_image(&out.join(format!("{stem}.png")), &film.to_image()).unwrap();
        }
    }
}
