//! glTF's `KHR_materials_transmission` and `KHR_materials_ior` ([`PbrTransmission`]): χ² of its
//! sampling against its pdf and `sample`/`eval`/`pdf` agreement; a white furnace (albedo ≤ 1,
//! the energy reflected by nearly smooth glass equal to Fresnel's closed form, written here in
//! f64); a glass slab's transmittance by a random walk through its two faces against the
//! closed form of the incoherent multiple reflections, `T = c (1 − F)/(1 + F)`; and the import
//! of files that use the extensions (also in `extensionsRequired`), their textures and their
//! bad values.

use glam::{UVec2, Vec2, Vec3};
use strata::material::{Bsdf, PbrTransmission};
use strata::sampling::{IndependentSampler, Sampler};

use crate::gltf::{chain, Doc};
use crate::materials::{chi2_bsdf_of, dir, uniforms};

fn pt(c: Vec3, m: f32, r: f32, t: f32, ior: f32) -> Bsdf {
    Bsdf::PbrTransmission(PbrTransmission::new(c, m, r, t, ior))
}

const ORANGE: Vec3 = Vec3::new(0.9, 0.5, 0.2);

/// (name, BSDF, wo) for the χ² tests.
fn cases() -> Vec<(&'static str, Bsdf, Vec3)> {
    vec![
        ("glass t 1 r 0.5, wo 30°", pt(ORANGE, 0.0, 0.5, 1.0, 1.5), dir(30.0)),
        ("glass t 1 r 0.3 ior 1.33, wo 70°", pt(ORANGE, 0.0, 0.3, 1.0, 1.33), dir(70.0)),
        ("half t 0.5 r 0.4, wo 45°", pt(ORANGE, 0.0, 0.4, 0.5, 1.5), dir(45.0)),
        ("mixed t 0.6 m 0.4 r 0.6 ior 1.7, wo 20°", pt(ORANGE, 0.4, 0.6, 0.6, 1.7), dir(20.0)),
        ("half t 0.5 r 0.5, wo from inside", pt(ORANGE, 0.0, 0.5, 0.5, 1.5), dir(130.0)),
        ("opaque ior 2, wo 60°", pt(ORANGE, 0.0, 0.4, 0.0, 2.0), dir(60.0)),
    ]
}

#[test]
fn transmission_chi2() {
    let cases = cases();
    for (i, (name, bsdf, wo)) in cases.iter().enumerate() {
        chi2_bsdf_of(name, bsdf, *wo, 700 + i as u64, cases.len());
    }
}

#[test]
fn transmission_sample_agrees_with_eval_and_pdf() {
    for (name, bsdf, _) in cases() {
        for deg in [0.0f32, 35.0, 70.0, 88.0, 120.0, 170.0] {
            let wo = dir(deg);
            let mut checked = 0;
            for (u_lobe, u) in uniforms(4000, 11) {
                let Some(s) = bsdf.sample(wo, u_lobe, u) else { continue };
                assert!(!s.is_specular && s.pdf > 0.0 && s.f.min_element() >= 0.0, "{name} {deg}°: {s:?}");
                let (f, pdf) = (bsdf.eval(wo, s.wi), bsdf.pdf(wo, s.wi));
                assert!((pdf - s.pdf).abs() <= 2e-3 * pdf, "{name} {deg}°: pdf {pdf} vs {}", s.pdf);
                assert!(
                    (f - s.f).abs().max_element() <= 2e-3 * f.max_element(),
                    "{name} {deg}°: {f} vs {}",
                    s.f
                );
                checked += 1;
            }
            assert!(checked > 2000, "{name} {deg}°: only {checked} samples");
        }
    }
}

/// Fresnel's unpolarised reflectance of a dielectric interface of relative index `eta`
/// (inside / outside) for light at `cos_i` outside (Hecht, *Optics*, §4.6), in f64.
fn fresnel(cos_i: f64, eta: f64) -> f64 {
    let sin_t2 = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin_t2 >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin_t2).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// Mean and standard error over `n` samples of the weight `f |cos θi| / pdf` (red channel)
/// of reflected (`reflected`) or transmitted samples, transmitted ones times `η'²` to undo
/// the radiance scaling (so the mean is a fraction of energy).
fn energy(bsdf: &Bsdf, eta: f64, wo: Vec3, n: u32, seed: u64, reflected: bool) -> (f64, f64) {
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for (u_lobe, u) in uniforms(n, seed) {
        let Some(s) = bsdf.sample(wo, u_lobe, u) else { continue };
        let same_side = s.wi.z * wo.z > 0.0;
        if same_side != reflected {
            continue;
        }
        let mut w = (s.f.x * s.wi.z.abs() / s.pdf) as f64;
        if !same_side {
            let etap = if wo.z > 0.0 { eta } else { 1.0 / eta };
            w *= etap * etap;
        }
        sum += w;
        sum2 += w * w;
    }
    let mean = sum / n as f64;
    (mean, ((sum2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt())
}

/// White furnace: white glass (full transmission) reflects and transmits at most what arrives
/// (partial transmission mixes in the core BRDF, which exceeds 1 towards grazing angles as
/// glTF defines it: `material_pbr.rs`, docs/materials.md); nearly smooth glass (roughness 0.01, the GGX α floor 10⁻³) reflects Fresnel's fraction and
/// transmits the rest, from outside and from inside (4σ plus 10⁻³ for the microfacet lobe's
/// width and single scattering).
#[test]
fn transmission_white_furnace() {
    const N: u32 = 200_000;
    for (t, m, r, ior) in
        [(1.0f32, 0.0f32, 0.5f32, 1.5f32), (1.0, 0.0, 0.2, 1.5), (1.0, 0.0, 0.7, 1.8), (1.0, 0.0, 1.0, 1.33)]
    {
        let bsdf = pt(Vec3::ONE, m, r, t, ior);
        for deg in [0.0f32, 45.0, 80.0, 135.0] {
            let (rm, rs) = energy(&bsdf, ior as f64, dir(deg), N, 41, true);
            let (tm, ts) = energy(&bsdf, ior as f64, dir(deg), N, 41, false);
            let (total, se) = (rm + tm, (rs * rs + ts * ts).sqrt());
            println!("furnace t {t} m {m} r {r} ior {ior}, θo {deg}°: {total:.5} ± {se:.5}");
            assert!(total <= 1.0 + 4.0 * se + 1e-5, "t {t} m {m} r {r} {deg}°: albedo {total} ± {se}");
        }
    }
    for ior in [1.5f64, 1.33, 2.0] {
        let bsdf = pt(Vec3::ONE, 0.0, 0.01, 1.0, ior as f32);
        // From inside at 160° (20° inside: below every critical angle here) and at 135° (45°:
        // total internal reflection for ior 1.5 and 2). Not at 150°: that is exactly ior 2's
        // critical angle (sin 30° = 1/2), where the smooth limit jumps from 0.11 to 1 and any
        // lobe width straddles it (measured 0.886 there).
        for deg in [0.0f64, 30.0, 60.0, 80.0, 160.0, 135.0] {
            let wo = dir(deg as f32);
            let cos = deg.to_radians().cos();
            let want = if cos > 0.0 { fresnel(cos, ior) } else { fresnel_inside(-cos, ior) };
            let (rm, rs) = energy(&bsdf, ior, wo, N, 43, true);
            let (tm, ts) = energy(&bsdf, ior, wo, N, 43, false);
            println!("ior {ior} θo {deg}°: R {rm:.5} ± {rs:.5} (Fresnel {want:.5}), T {tm:.5} ± {ts:.5}");
            assert!((rm - want).abs() < 4.0 * rs + 1e-3, "ior {ior} {deg}°: R {rm} ± {rs}, Fresnel {want}");
            assert!((tm - (1.0 - want)).abs() < 4.0 * ts + 1e-3, "ior {ior} {deg}°: T {tm} ± {ts}");
        }
    }
}

/// Fresnel reflectance for light inside (index `eta`) meeting the surface at `cos_i`: total
/// internal reflection past the critical angle, else the outside value at the refracted angle
/// (Stokes' relations: `R` is the same either way along one path).
fn fresnel_inside(cos_i: f64, eta: f64) -> f64 {
    let sin_o2 = eta * eta * (1.0 - cos_i * cos_i);
    if sin_o2 >= 1.0 {
        1.0
    } else {
        fresnel((1.0 - sin_o2).sqrt(), eta)
    }
}

/// A slab of nearly smooth tinted glass (roughness 0.01) between two parallel faces, lit from
/// above at `theta`: a random walk with the BSDF's samples, the bottom face's frame the top's
/// turned over (outside is below it). Returns the transmitted throughput (RGB) and its
/// standard error (red).
fn slab(bsdf: &Bsdf, theta: f64, n: u32, seed: u64) -> (Vec3, f64) {
    let mut sampler = IndependentSampler::new(1, seed);
    let (mut sum, mut sum2) = (Vec3::ZERO, 0.0f64);
    let flip = |v: Vec3| Vec3::new(v.x, -v.y, -v.z);
    for i in 0..n {
        sampler.start_pixel_sample(UVec2::ZERO, i);
        let (s, c) = theta.sin_cos();
        let mut d = Vec3::new(-s as f32, 0.0, -c as f32); // travel direction, world
        let mut top = true;
        let mut weight = Vec3::ONE;
        for _ in 0..64 {
            let wo = if top { -d } else { flip(-d) };
            let u = sampler.next_2d();
            let Some(smp) = bsdf.sample(wo, sampler.next_1d(), u) else { break };
            weight *= smp.f * smp.wi.z.abs() / smp.pdf;
            d = if top { smp.wi } else { flip(smp.wi) };
            match (top, d.z > 0.0) {
                (true, true) => break,        // reflected back out of the top
                (true, false) => top = false, // into the slab, towards the bottom
                (false, false) => {
                    sum += weight; // out of the bottom
                    sum2 += (weight.x as f64).powi(2);
                    break;
                }
                (false, true) => top = true, // reflected inside, back up
            }
        }
    }
    let mean = sum / n as f32;
    let var = (sum2 / n as f64 - (mean.x as f64).powi(2)).max(0.0);
    (mean, (var / n as f64).sqrt())
}

/// The slab transmits `c Σ (1 − F)² F²ᵏ = c (1 − F)/(1 + F)`, `F` Fresnel's reflectance at the
/// angle of incidence (the inside angle has the same `F`): the tint once (entering), the
/// radiance scalings `1/η²` in and `η²` out cancelling. At 0° that is the measured
/// (polarisation-free) value; off normal it is the unpolarised model Strata renders with.
/// Tolerance 4σ plus 2·10⁻³ for the lobe width.
#[test]
fn glass_slab_transmittance_matches_fresnel() {
    let c = Vec3::new(0.8, 0.5, 0.3);
    for ior in [1.5f64, 1.7] {
        let bsdf = pt(c, 0.0, 0.01, 1.0, ior as f32);
        for deg in [0.0f64, 45.0, 70.0] {
            let f = fresnel(deg.to_radians().cos(), ior);
            let want = (1.0 - f) / (1.0 + f);
            let (t, se) = slab(&bsdf, deg.to_radians(), 200_000, 61);
            println!("slab ior {ior} {deg}°: T {t} ± {se:.5}, closed form {want:.5} × c");
            for k in 0..3 {
                let w = want * c[k] as f64;
                let tol = (4.0 * se + 2e-3) * c[k] as f64 / c.x as f64;
                assert!((t[k] as f64 - w).abs() < tol, "ior {ior} {deg}° channel {k}: {} vs {w}", t[k]);
            }
        }
    }
}

/// A one-triangle glTF file with material JSON `material` and top-level members `extra`,
/// loaded with its materials.
fn import(name: &str, material: &str, extra: &str) -> Result<strata::scene::gltf::GltfMesh, String> {
    let dir = tempfile::tempdir().unwrap();
    let mut doc = Doc::default();
    let p = doc.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let t = doc.vec2(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p},"TEXCOORD_0":{t}}},"material":0}}]}}],
          "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0,"materials":[{material}]{extra}"#
    );
    let path = dir.path().join(name);
    std::fs::write(&path, doc.gltf(&rest)).unwrap();
    strata::scene::gltf::load_gltf_with_materials(&path).map_err(|e| chain(&e))
}

const USED: &str = r#","extensionsUsed":["KHR_materials_transmission","KHR_materials_ior"],"extensionsRequired":["KHR_materials_transmission","KHR_materials_ior"]"#;

#[test]
fn gltf_transmission_and_ior_import() {
    // Full transmission, ior 1.33, roughness 0.2, a base colour: the tinted rough dielectric.
    let m = r#"{"pbrMetallicRoughness":{"baseColorFactor":[0.8,0.6,0.4,1],"metallicFactor":0,"roughnessFactor":0.2},
        "extensions":{"KHR_materials_transmission":{"transmissionFactor":1},"KHR_materials_ior":{"ior":1.33}}}"#;
    let g = import("glass.gltf", m, USED).unwrap();
    let want = PbrTransmission {
        base_color: Vec3::new(0.8, 0.6, 0.4),
        metallic: 0.0,
        alpha: Vec2::splat(0.2 * 0.2),
        transmission: 1.0,
        eta: 1.33,
    };
    assert_eq!(g.materials[0].bsdf_at(Vec2::ZERO), Bsdf::PbrTransmission(want));
    assert!(g.materials[0].bsdf_at(Vec2::ZERO).is_transmissive());
    // Transmission without KHR_materials_ior: ior 1.5; partial, on a half metal.
    let m = r#"{"pbrMetallicRoughness":{"metallicFactor":0.5,"roughnessFactor":0.5},
        "extensions":{"KHR_materials_transmission":{"transmissionFactor":0.25}}}"#;
    let used = r#","extensionsUsed":["KHR_materials_transmission"]"#;
    let g = import("half.gltf", m, used).unwrap();
    let Bsdf::PbrTransmission(b) = g.materials[0].bsdf_at(Vec2::ZERO) else { panic!("not transmissive") };
    assert_eq!((b.metallic, b.transmission, b.eta, b.alpha.x), (0.5, 0.25, 1.5, 0.25));
    // KHR_materials_ior alone (no transmission) changes the core BRDF's F0.
    let m = r#"{"extensions":{"KHR_materials_ior":{"ior":2.0}}}"#;
    let g = import("ior.gltf", m, r#","extensionsUsed":["KHR_materials_ior"]"#).unwrap();
    let Bsdf::PbrTransmission(b) = g.materials[0].bsdf_at(Vec2::ZERO) else { panic!("ior lost") };
    assert_eq!((b.transmission, b.eta), (0.0, 2.0));
    assert!((b.f0() - 1.0 / 9.0).abs() < 1e-6, "F0 {} for ior 2", b.f0());
    // Neither: the plain core BRDF, as before the extensions were read.
    let g = import("plain.gltf", r#"{"pbrMetallicRoughness":{"metallicFactor":0}}"#, "").unwrap();
    assert!(matches!(g.materials[0].bsdf_at(Vec2::ZERO), Bsdf::MetallicRoughness(_)));
}

#[test]
fn gltf_transmission_texture_multiplies_the_factor() {
    use strata::image_io::{write_image, Image};
    use strata::material::texture::srgb_to_linear;
    let dir = tempfile::tempdir().unwrap();
    // A 2 × 1 PNG of data: red byte 255 on the left texel, 51 (0.2) on the right (`write_image`
    // encodes to sRGB, so it is given the bytes' sRGB-decoded values).
    let mut image = Image::rgb(2, 1);
    image.pixels.copy_from_slice(&[1.0, 0.0, 0.0, srgb_to_linear(0.2), 0.0, 0.0]);
    let png_path = dir.path().join("t.png");
    write_image(&png_path, &image).unwrap();
    let m = r#"{"pbrMetallicRoughness":{"metallicFactor":0},
        "extensions":{"KHR_materials_transmission":{"transmissionFactor":0.5,"transmissionTexture":{"index":0}}}}"#;
    let extra = r#","textures":[{"source":0,"sampler":0}],"samplers":[{"wrapS":33071,"wrapT":33071,"magFilter":9728}],"images":[{"uri":"t.png"}],"extensionsUsed":["KHR_materials_transmission"]"#;
    // The image beside the file.
    let mut doc = Doc::default();
    let p = doc.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let t = doc.vec2(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p},"TEXCOORD_0":{t}}},"material":0}}]}}],
          "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0,"materials":[{m}]{extra}"#
    );
    let path = dir.path().join("tex.gltf");
    std::fs::write(&path, doc.gltf(&rest)).unwrap();
    let g = strata::scene::gltf::load_gltf_with_materials(&path).map_err(|e| chain(&e)).unwrap();
    // Texel centres (u 0.25 and 0.75; Strata's v is flipped, the image one row high).
    for (u, want) in [(0.25f32, 0.5f32), (0.75, 0.5 * 51.0 / 255.0)] {
        let Bsdf::PbrTransmission(b) = g.materials[0].bsdf_at(Vec2::new(u, 0.5)) else { panic!() };
        assert!((b.transmission - want).abs() < 1e-6, "u {u}: transmission {} vs {want}", b.transmission);
    }
    assert!(g.files.iter().any(|f| f.ends_with("t.png")), "the texture is a dependency");
}

#[test]
fn gltf_transmission_errors_name_the_path() {
    for (ext, want) in [
        (
            r#""KHR_materials_transmission":{"transmissionFactor":1.5}"#,
            "materials[0].extensions.KHR_materials_transmission.transmissionFactor: must be in [0, 1]",
        ),
        (
            r#""KHR_materials_ior":{"ior":0.5}"#,
            "materials[0].extensions.KHR_materials_ior.ior: must be finite and more than 1",
        ),
        (r#""KHR_materials_ior":{"ior":0}"#, "materials[0].extensions.KHR_materials_ior.ior"),
    ] {
        let m = format!(r#"{{"extensions":{{{ext}}}}}"#);
        let e = import("bad.gltf", &m, USED).err().expect("accepted");
        assert!(e.contains(want), "{e}");
        assert!(!e.contains('\n'), "one line: {e}");
    }
}
