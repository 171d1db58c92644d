//! glTF emission as area lights, on files the tests write: a down-facing emissive square above
//! the white floor lights it as the closed form of a uniform Lambertian rectangle says (the
//! point-to-rectangle form factor), `KHR_materials_emissive_strength` multiplies the factor, an
//! `emissiveTexture` (sRGB PNG in the buffer) varies the radiance over the square as a
//! quadrature of the irradiance integral over the texture's bilinear radiance says, by light
//! sampling, BSDF sampling and MIS alike (so the light sample and the BSDF hit see the same
//! texel), the light's selection power uses the texture's mean, and bad values are one line
//! naming the glTF path. `doubleSided`: a single-sided emitter lights only its front side, a
//! double-sided one both; the back of a surface (double-sided or not: Strata does not cull) is
//! shaded as its front with the normal flipped.

use std::path::Path;

use glam::Vec3;
use strata::accel::Backend;
use strata::light::Light;
use strata::scene::{self, LoadedScene};

use crate::gltf::{chain, Doc};
use crate::util;

/// Half the emissive square's side, and its height above the floor.
const A: f64 = 0.5;
const H: f64 = 1.0;

/// The floor of [`util::FLOOR`] (direct lighting, `strategy`), lit only by a glTF file `name`
/// written into `d`: one square `2A` wide at height `H` facing down (its front, by the
/// winding; up with `"up"` in `strategy`, as `"mis up"`), `TEXCOORD_0` `u` from 0 at `x = −A` to 1 at `x = A`, with material `material`
/// (JSON) and `extra` top-level members; `png` is put in the buffer as `images[0]`.
fn lamp(
    d: &Path,
    name: &str,
    strategy: &str,
    material: &str,
    extra: &str,
    png: Option<&[u8]>,
) -> Result<LoadedScene, String> {
    let (a, h) = (A as f32, H as f32);
    let mut doc = Doc::default();
    let p = doc.vec3(&[[-a, h, -a], [a, h, -a], [a, h, a], [-a, h, a]]);
    let t = doc.vec2(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
    let (strategy, up) = match strategy.strip_suffix(" up") {
        Some(s) => (s, true),
        None => (strategy, false),
    };
    let i = doc.u16s(if up { &[0, 2, 1, 0, 3, 2] } else { &[0, 1, 2, 0, 2, 3] });
    let images = match png {
        Some(bytes) => {
            let view = doc.accessor(bytes, bytes.len(), "SCALAR", 5121);
            format!(r#","images":[{{"bufferView":{view},"mimeType":"image/png"}}]"#)
        }
        None => String::new(),
    };
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p},"TEXCOORD_0":{t}}},"indices":{i},"material":0}}]}}],
          "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0,"materials":[{material}]{images}{extra}"#
    );
    std::fs::write(d.join(name), doc.gltf(&rest)).unwrap();
    let extra = format!("[[shapes]]\ntype = \"gltf\"\nfile = \"{}\"\n", d.join(name).display());
    let text = util::FLOOR
        .replace(
            "integrator = \"direct\"",
            &format!("integrator = \"direct\"\nlight_sampling = \"{strategy}\""),
        )
        .replace("{extra}", &extra);
    util::try_parse(&text, "floor.toml").map_err(|e| chain(&e))
}

/// The form factor from a floor point to the rectangle `[0, X] × [0, Y]` (in units of the
/// height) of a parallel plane whose corner is straight above it (Howell's catalogue, C-11),
/// extended as an odd function of `X` and of `Y`, so that rectangles not above the point are
/// sums of signed corner rectangles.
fn corner_form_factor(x: f64, y: f64) -> f64 {
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * std::f64::consts::PI)
}

/// The radiance a white (albedo 1) Lambertian floor point `(x0, 0, z0)` reflects under the
/// square of uniform radiance `l`: `ρ/π · E = l · F`.
fn closed_form(l: f64, x0: f64, z0: f64) -> f64 {
    let (x1, x2, z1, z2) = ((-A - x0) / H, (A - x0) / H, (-A - z0) / H, (A - z0) / H);
    l * (corner_form_factor(x2, z2) - corner_form_factor(x1, z2) - corner_form_factor(x2, z1)
        + corner_form_factor(x1, z1))
}

/// The same by the midpoint rule on an `n × n` grid for a radiance `l(x)` varying along `x`:
/// `(1/π) ∫ l · H² / r⁴ dA`.
fn quadrature(l: impl Fn(f64) -> f64, x0: f64, z0: f64, n: usize) -> f64 {
    let step = 2.0 * A / n as f64;
    let mut sum = 0.0;
    for i in 0..n {
        let x = -A + (i as f64 + 0.5) * step;
        let lx = l(x);
        for j in 0..n {
            let z = -A + (j as f64 + 0.5) * step;
            let r2 = (x - x0).powi(2) + (z - z0).powi(2) + H * H;
            sum += lx * H * H / (r2 * r2);
        }
    }
    sum * step * step / std::f64::consts::PI
}

/// The floor's red radiance at `x` by `n` samples (seed fixed), within 4 standard errors plus
/// `1e-3` relative of `truth`.
fn check(scene: &LoadedScene, x: Vec3, n: u32, truth: f64, what: &str) {
    let r = util::renderer(scene, Backend::Embree);
    let est = util::estimate_at(&r, x, n, 23);
    let tol = 1e-3 * truth + 4.0 * est.std_error();
    assert!((est.mean() - truth).abs() <= tol, "{what} at {x}: {} vs {truth} (tol {tol})", est.mean());
}

/// The selection power of the scene's area lights.
fn power(scene: &LoadedScene) -> f32 {
    scene.world.lights.lights.iter().map(|l| if let Light::Area(a) = l { a.power() } else { 0.0 }).sum()
}

/// The IEC 61966-2-1 decoding of an 8-bit sRGB value.
fn srgb_decode(byte: f64) -> f64 {
    let s = byte / 255.0;
    if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

#[test]
fn a_gltf_emissive_square_lights_the_floor_as_its_form_factor_says() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let black = r#""pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1]}"#;
    let points = [(0.0, 0.0), (0.3, 0.2), (1.2, -0.4)];
    // Sanity of the two references against each other.
    for &(x, z) in &points {
        let (c, q) = (closed_form(1.0, x, z), quadrature(|_| 1.0, x, z, 400));
        assert!((c - q).abs() < 1e-5 * c, "closed form {c}, quadrature {q}");
    }
    // emissiveFactor alone: radiance 0.8 (red).
    let s = lamp(d, "plain.gltf", "mis", &format!(r#"{{{black},"emissiveFactor":[0.8,0.4,0.2]}}"#), "", None)
        .unwrap();
    assert!(s.world.lights.lights.iter().all(|l| matches!(l, Light::Area(_))), "area lights only");
    for &(x, z) in &points {
        check(&s, Vec3::new(x as f32, 0.0, z as f32), 20000, closed_form(0.8, x, z), "factor");
    }
    // KHR_materials_emissive_strength 5 multiplies it: radiance 4.
    let strong = format!(
        r#"{{{black},"emissiveFactor":[0.8,0.4,0.2],"extensions":{{"KHR_materials_emissive_strength":{{"emissiveStrength":5}}}}}}"#
    );
    let used = r#","extensionsUsed":["KHR_materials_emissive_strength"],"extensionsRequired":["KHR_materials_emissive_strength"]"#;
    let s = lamp(d, "strong.gltf", "mis", &strong, used, None).unwrap();
    for &(x, z) in &points {
        check(&s, Vec3::new(x as f32, 0.0, z as f32), 20000, closed_form(4.0, x, z), "strength 5");
    }
    // The light's power for selection (summed over the triangles the light tree may split it
    // into): π · area · luminance(radiance), one side.
    let want = std::f32::consts::PI * 1.0 * (4.0 * 0.2126 + 2.0 * 0.7152 + 1.0 * 0.0722);
    assert!((power(&s) - want).abs() < 1e-4 * want, "power {} vs {want}", power(&s));
    // One-sided: above the square nothing is lit (the floor point sees its back).
    let above = s.world.lights.lights[0].sample(
        &s.world.geometry,
        Vec3::new(0.0, 2.0, 0.0),
        0.0,
        strata::light::LightSampling::Area,
        0.5,
        glam::Vec2::splat(0.5),
    );
    assert!(above.is_none(), "a one-sided light gives no sample behind it");
}

#[test]
fn a_gltf_emissive_texture_varies_the_radiance_for_light_and_bsdf_sampling_alike() {
    use strata::image_io::{linear_to_srgb, write_image, Image};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A 2 × 1 PNG: left texel 1, right texel 0.2 (linear, stored sRGB-encoded).
    let mut image = Image::rgb(2, 1);
    image.pixels.copy_from_slice(&[1.0, 1.0, 1.0, 0.2, 0.2, 0.2]);
    write_image(&d.join("e.png"), &image).unwrap();
    let png = std::fs::read(d.join("e.png")).unwrap();
    let (left, right) = (1.0, srgb_decode((linear_to_srgb(0.2) as f64 * 255.0).round()));
    // Bilinear between the texel centres u = 1/4 and 3/4, clamped beyond (wrapS CLAMP_TO_EDGE),
    // times factor 1 and strength 3.
    let radiance = |x: f64| {
        let s = ((x + A) / (2.0 * A) * 2.0 - 0.5).clamp(0.0, 1.0);
        3.0 * (left + (right - left) * s)
    };
    let material = r#"{"pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1]},"emissiveFactor":[1,1,1],
        "emissiveTexture":{"index":0},"extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":3}}}"#;
    let extra = r#","textures":[{"source":0,"sampler":0}],"samplers":[{"wrapS":33071}],"extensionsUsed":["KHR_materials_emissive_strength"]"#;
    let points = [(-0.4, 0.0), (0.0, 0.1), (0.45, -0.2)];
    for (strategy, n) in [("mis", 50000), ("area", 50000), ("bsdf", 200000)] {
        let s = lamp(d, "tex.gltf", strategy, material, extra, Some(&png)).unwrap();
        for &(x, z) in &points {
            let truth = quadrature(radiance, x, z, 400);
            check(&s, Vec3::new(x as f32, 0.0, z as f32), n, truth, &format!("texture, {strategy}"));
        }
        // Selection power with the texture's mean (texels 1 and 0.2: grey), times 3.
        let want = (std::f64::consts::PI * 3.0 * (left + right) / 2.0) as f32;
        assert!((power(&s) - want).abs() < 1e-4 * want, "power {} vs {want}", power(&s));
    }
}

#[test]
fn bad_gltf_emission_values_are_one_line_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        (r#"{"emissiveFactor":[0.5,-0.1,0]}"#, "", "materials[0].emissiveFactor"),
        (r#"{"emissiveFactor":[0.5,2,0]}"#, "", "materials[0].emissiveFactor"),
        (
            r#"{"emissiveFactor":[1,1,1],"extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":-2}}}"#,
            "",
            "materials[0].extensions.KHR_materials_emissive_strength.emissiveStrength",
        ),
        (r#"{"emissiveFactor":[1,1,1],"emissiveTexture":{"index":3}}"#, "", "materials[0].emissiveTexture"),
    ];
    for (k, (material, extra, want)) in cases.into_iter().enumerate() {
        let e = lamp(d, &format!("bad{k}.gltf"), "mis", material, extra, None).map(drop).unwrap_err();
        assert!(e.contains("shapes[1].file: cannot load") && e.contains(want), "case {k}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
}

/// `doubleSided`: the square turned to face up (the floor sees its back) lights nothing when
/// single-sided and the closed form when double-sided, whose power counts both sides.
#[test]
fn a_double_sided_gltf_emitter_lights_both_sides_a_single_sided_one_its_front() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let material = |double: bool| {
        format!(
            r#"{{"pbrMetallicRoughness":{{"baseColorFactor":[0,0,0,1]}},"emissiveFactor":[0.8,0.4,0.2],"doubleSided":{double}}}"#
        )
    };
    let one = lamp(d, "one.gltf", "mis up", &material(false), "", None).unwrap();
    let two = lamp(d, "two.gltf", "mis up", &material(true), "", None).unwrap();
    for (x, z) in [(0.0, 0.0), (0.3, 0.2)] {
        let at = Vec3::new(x as f32, 0.0, z as f32);
        let est = util::estimate_at(&util::renderer(&one, Backend::Embree), at, 2000, 29);
        assert_eq!(est.mean(), 0.0, "a single-sided emitter's back is dark");
        check(&two, at, 20000, closed_form(0.8, x, z), "double-sided, seen from the back");
    }
    let lum = 0.8 * 0.2126 + 0.4 * 0.7152 + 0.2 * 0.0722;
    let want = std::f32::consts::PI * 2.0 * lum;
    assert!((power(&two) - want).abs() < 1e-4 * want, "two sides: power {} vs {want}", power(&two));
    assert!((power(&one) - want / 2.0).abs() < 1e-4 * want, "one side: power {}", power(&one));
}

/// The back of a glTF surface, double-sided or not, is shaded as the front of the same
/// material with its normal flipped: a pbr quad whose front faces down, lit from above by a
/// point light and seen from above, reflects what a TOML quad of the same `pbr` material facing
/// up does (direct light from a point light is deterministic: equal to 10⁻⁵).
#[test]
fn the_back_of_a_gltf_surface_is_shaded_as_its_front_with_the_normal_flipped() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = |shape: &str| {
        let text = format!(
            r#"
            [camera]
            from = [0, 5, 5]
            to = [0, 0, 0]
            fov = 40
            [render]
            integrator = "direct"
            [materials.pbr]
            type = "pbr"
            base_color = [0.8, 0.6, 0.4]
            metallic = 0.3
            roughness = 0.5
            [[lights]]
            type = "point"
            position = [0.5, 2, 0.3]
            intensity = [1, 1, 1]
            [[shapes]]
            {shape}
            "#
        );
        scene::parse(&text, &d.join("scene.toml"), d).unwrap_or_else(|e| panic!("{}", chain(&e)))
    };
    let front = scene(
        "type = \"quad\"\nmaterial = \"pbr\"\nvertices = [[-2, 0, 2], [2, 0, 2], [2, 0, -2], [-2, 0, -2]]",
    );
    let mut backs = Vec::new();
    for double in [true, false] {
        let mut doc = Doc::default();
        // Wound to face down (−y): the camera above sees its back.
        let p = doc.vec3(&[[-2.0, 0.0, -2.0], [2.0, 0.0, -2.0], [2.0, 0.0, 2.0], [-2.0, 0.0, 2.0]]);
        let i = doc.u16s(&[0, 1, 2, 0, 2, 3]);
        let rest = format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"indices":{i},"material":0}}]}}],
              "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0,
              "materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.8,0.6,0.4,1],"metallicFactor":0.3,"roughnessFactor":0.5}},"doubleSided":{double}}}]"#
        );
        let name = format!("back-{double}.gltf");
        std::fs::write(d.join(&name), doc.gltf(&rest)).unwrap();
        let s = scene(&format!("type = \"gltf\"\nfile = \"{name}\""));
        let g = &s.world.geometry;
        assert!(g.world_triangle(0, 0, 0.0)[0].y == 0.0, "the glTF quad is the only shape");
        backs.push(s);
    }
    for x in [Vec3::ZERO, Vec3::new(0.7, 0.0, -0.5), Vec3::new(-1.2, 0.0, 0.9)] {
        let want = util::estimate_at(&util::renderer(&front, Backend::Embree), x, 16, 31).mean();
        assert!(want > 0.0);
        for (k, back) in backs.iter().enumerate() {
            let got = util::estimate_at(&util::renderer(back, Backend::Embree), x, 16, 31).mean();
            assert!((got - want).abs() <= 1e-5 * want, "back {k} at {x}: {got} vs the front's {want}");
        }
    }
}
