//! glTF `normalTexture` (glTF 2.0 §3.9.3): a flat quad facing +z with a constant normal map,
//! checked against normals and radiance computed by hand in f64. The texel's bytes are written
//! as they are (`write_srgb8`), so the encoded normal is `2·byte/255 − 1` exactly (the texture
//! is linear data: an sRGB decode would move it far off); the tangent frame is glTF's: `T` along
//! increasing `u`, `B = w · (N × T)` towards the image's top (decreasing glTF `v`). Both uv
//! layouts are checked, the standard one (`u` along +x, the image's top at +y: `w = +1`) and
//! the mirrored one (`u` along −x: `T = −x`, `w = −1`, `B` still +y), each with the file's
//! `TANGENT` and with MikkTSpace's, which must agree; a `TANGENT` turned 90° shows that the
//! file's is read, and one on a primitive without `NORMAL` that it is ignored (the spec's rule).

use std::path::Path;

use glam::{DVec3, UVec2, Vec3};
use strata::context::RenderContext;
use strata::geometry::Ray;
use strata::sampling::{Sampler, SamplerConfig, SamplerType};
use strata::scene::{self, LoadedScene};

use crate::gltf::{chain, Doc};

/// The normal texture's one texel: a normal tilted towards +u and +v (tangent space).
const TEXEL: [u8; 3] = [191, 159, 233];

/// The texel decoded by hand: `2·byte/255 − 1`.
fn encoded() -> DVec3 {
    DVec3::from(TEXEL.map(|b| 2.0 * f64::from(b) / 255.0 - 1.0))
}

/// One quad's layout and tangents.
#[derive(Clone, Copy)]
struct Quad {
    /// `u` runs along −x instead of +x.
    mirrored: bool,
    /// The file's `TANGENT` (the same at every vertex), if any.
    tangent: Option<[f32; 4]>,
    /// Whether the primitive has `NORMAL` (+z).
    normals: bool,
    /// `normalTexture.scale`.
    scale: f32,
}

/// Writes the quad `[0, 1]² × {0}` (facing +z) with the normal map and loads it in a scene with
/// `extra` TOML (lights, render settings).
fn load(d: &Path, name: &str, q: Quad, material: Option<&str>, extra: &str) -> Result<LoadedScene, String> {
    strata::image_io::write_srgb8(&d.join("n.png"), 1, 1, &TEXEL).unwrap();
    let png = std::fs::read(d.join("n.png")).unwrap();
    let mut doc = Doc::default();
    let p = doc.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]);
    // glTF uv: the image's top (v = 0) at y = 1.
    let uv = if q.mirrored {
        doc.vec2(&[[1.0, 1.0], [0.0, 1.0], [0.0, 0.0], [1.0, 0.0]])
    } else {
        doc.vec2(&[[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    };
    let i = doc.u16s(&[0, 1, 2, 0, 2, 3]);
    let mut attributes = format!(r#""POSITION":{p},"TEXCOORD_0":{uv}"#);
    if q.normals {
        let n = doc.vec3(&[[0.0, 0.0, 1.0]; 4]);
        attributes += &format!(r#","NORMAL":{n}"#);
    }
    if let Some(t) = q.tangent {
        let b: Vec<u8> = [t; 4].iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let t = doc.accessor(&b, 4, "VEC4", 5126);
        attributes += &format!(r#","TANGENT":{t}"#);
    }
    let view = doc.accessor(&png, png.len(), "SCALAR", 5121);
    let default_material = format!(
        r#"{{"pbrMetallicRoughness":{{"baseColorFactor":[0.8,0.8,0.8,1],"metallicFactor":0,"roughnessFactor":1}},
            "normalTexture":{{"index":0,"scale":{}}}}}"#,
        q.scale
    );
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{{attributes}}},"indices":{i},"material":0}}]}}],
          "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0,
          "materials":[{}],"textures":[{{"source":0}}],
          "images":[{{"bufferView":{view},"mimeType":"image/png"}}]"#,
        material.map_or(default_material, str::to_string)
    );
    std::fs::write(d.join(name), doc.gltf(&rest)).unwrap();
    let text = format!(
        "[camera]\nfrom = [0.5, 0.5, 3]\nto = [0.5, 0.5, 0]\nfov = 40\n{extra}\n[[shapes]]\ntype = \"gltf\"\nfile = \"{name}\"\n"
    );
    scene::parse(&text, &d.join("scene.toml"), d).map_err(|e| chain(&e))
}

/// `normalize(T·s·x + B·s·y + N·z)` of the encoded texel, by hand.
fn by_hand(t: DVec3, b: DVec3, scale: f64) -> DVec3 {
    let c = encoded();
    (t * (scale * c.x) + b * (scale * c.y) + DVec3::Z * c.z).normalize()
}

/// The shading normal at `(x, y)` on the quad (both triangles are probed by the caller).
fn normal_at(ctx: &RenderContext, x: f32, y: f32) -> Vec3 {
    let ray = Ray::new(Vec3::new(x, y, 2.0), Vec3::NEG_Z, 0.0);
    let hit = ctx.intersect(&ray).expect("the ray hits the quad");
    ctx.interaction(&ray, &hit).ns
}

backend_test!(a_normal_map_tilts_the_shading_normal_in_gltfs_tangent_frame, |backend| {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (x, y) = (DVec3::X, DVec3::Y);
    let quad = |mirrored, tangent, normals, scale| Quad { mirrored, tangent, normals, scale };
    // (layout, expected T, expected B): B is +y (the image's top) in both layouts.
    let cases = [
        ("standard, TANGENT", quad(false, Some([1.0, 0.0, 0.0, 1.0]), true, 1.0), x, y, 1.0),
        ("standard, MikkTSpace", quad(false, None, true, 1.0), x, y, 1.0),
        ("standard, MikkTSpace, scale 0.5", quad(false, None, true, 0.5), x, y, 0.5),
        ("standard, TANGENT, scale 0.5", quad(false, Some([1.0, 0.0, 0.0, 1.0]), true, 0.5), x, y, 0.5),
        ("mirrored, TANGENT", quad(true, Some([-1.0, 0.0, 0.0, -1.0]), true, 1.0), -x, y, 1.0),
        ("mirrored, MikkTSpace", quad(true, None, true, 1.0), -x, y, 1.0),
        ("mirrored, MikkTSpace, scale 0.5", quad(true, None, true, 0.5), -x, y, 0.5),
        // The file's TANGENT is what is used: turned to +y, B = z × y = −x.
        ("standard, TANGENT along +y", quad(false, Some([0.0, 1.0, 0.0, 1.0]), true, 1.0), y, -x, 1.0),
        // Without NORMAL the spec ignores TANGENT: flat normals and MikkTSpace's tangents.
        ("no NORMAL, TANGENT ignored", quad(false, Some([0.0, 1.0, 0.0, 1.0]), false, 1.0), x, y, 1.0),
        ("mirrored, no NORMAL", quad(true, None, false, 1.0), -x, y, 1.0),
    ];
    for (k, (what, q, t, b, scale)) in cases.into_iter().enumerate() {
        let s = load(d, &format!("q{k}.gltf"), q, None, "").unwrap();
        let ctx = RenderContext::new(s.world.clone(), backend).unwrap();
        let want = by_hand(t, b, scale);
        // The quad's two triangles ((0,0),(1,0),(1,1)) and ((0,0),(1,1),(0,1)).
        for (px, py) in [(0.7, 0.2), (0.25, 0.6)] {
            let got = normal_at(&ctx, px, py).as_dvec3();
            assert!((got - want).length() < 1e-5, "{what} at ({px}, {py}): {got} vs by hand {want}");
        }
    }
    // Not the unperturbed normal, nor the sRGB-decoded texel's: the check above is sharp.
    assert!((by_hand(x, y, 1.0) - DVec3::Z).length() > 0.3);
});

/// The BRDF of glTF's Appendix B (metallic 0) for `base`, roughness 1 (`α = 1`: `D = 1/π`,
/// `Λ(w) = (1/cos θ − 1)/2`), at unit normal `n`, by hand.
fn appendix_b(base: f64, n: DVec3, wo: DVec3, wi: DVec3) -> f64 {
    let h = (wo + wi).normalize();
    let f = 0.04 + 0.96 * (1.0 - wo.dot(h).abs()).powi(5);
    let (co, ci) = (n.dot(wo), n.dot(wi));
    let lambda = |c: f64| 0.5 * (1.0 / c - 1.0);
    let g2 = 1.0 / (1.0 + lambda(co) + lambda(ci));
    let specular = std::f64::consts::FRAC_1_PI * g2 / (4.0 * co * ci);
    base * (1.0 - f) * std::f64::consts::FRAC_1_PI + f * specular
}

backend_test!(a_normal_mapped_quad_reflects_a_distant_light_as_its_tilted_normal_says, |backend| {
    // Direct lighting from a directional light is deterministic: the radiance towards the
    // camera ray is f(wo, wi) · E · cos(n_s, wi) exactly (up to f32 rounding: 10⁻⁴ relative).
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let to_light = DVec3::new(0.3, 0.2, 1.0).normalize();
    let irradiance = 2.0;
    let extra = format!(
        "[render]\nintegrator = \"direct\"\n[[lights]]\ntype = \"directional\"\ndirection = [{}, {}, {}]\nirradiance = [{irradiance}, {irradiance}, {irradiance}]\n",
        -to_light.x, -to_light.y, -to_light.z
    );
    let wo = DVec3::Z;
    let plain = r#"{"pbrMetallicRoughness":{"baseColorFactor":[0.8,0.8,0.8,1],"metallicFactor":0,"roughnessFactor":1}}"#;
    let q = |mirrored, scale| Quad { mirrored, tangent: None, normals: true, scale };
    let cases = [
        ("no normal map", q(false, 1.0), Some(plain), DVec3::Z),
        ("standard", q(false, 1.0), None, by_hand(DVec3::X, DVec3::Y, 1.0)),
        ("standard, scale 0.5", q(false, 0.5), None, by_hand(DVec3::X, DVec3::Y, 0.5)),
        ("mirrored", q(true, 1.0), None, by_hand(-DVec3::X, DVec3::Y, 1.0)),
    ];
    for (k, (what, quad, material, n)) in cases.into_iter().enumerate() {
        let s = load(d, &format!("r{k}.gltf"), quad, material, &extra).unwrap();
        let renderer = crate::util::renderer(&s, backend);
        let l = renderer.install(|| {
            let (integrator, ctx) = (renderer.integrator(), renderer.context());
            let mut sampler = SamplerConfig::new(SamplerType::Independent, 1, 7).build();
            sampler.start_pixel_sample(UVec2::ZERO, 0);
            let ray = Ray::new(Vec3::new(0.4, 0.45, 2.0), Vec3::NEG_Z, 0.0);
            integrator.li(ray, ctx, &mut sampler).radiance
        });
        let cos = n.dot(to_light);
        let truth = appendix_b(0.8, n, wo, to_light) * irradiance * cos;
        for c in l.to_array() {
            let c = f64::from(c);
            assert!((c - truth).abs() <= 1e-4 * truth, "{what}: radiance {c} vs by hand {truth} (cos {cos})");
        }
    }
});

#[test]
fn bad_normal_maps_and_tangents_are_one_line_naming_the_gltf_path() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let q = Quad { mirrored: false, tangent: None, normals: true, scale: 1.0 };
    let bad_index = r#"{"normalTexture":{"index":4}}"#;
    let e = load(d, "index.gltf", q, Some(bad_index), "").map(drop).unwrap_err();
    assert!(
        e.contains("shapes[0].file: cannot load") && e.contains("materials[0].normalTexture.index"),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");
    let bad_transform =
        r#"{"normalTexture":{"index":0,"extensions":{"KHR_texture_transform":{"scale":[1]}}}}"#;
    let e = load(d, "transform.gltf", q, Some(bad_transform), "").map(drop).unwrap_err();
    assert!(e.contains("materials[0].normalTexture.extensions.KHR_texture_transform.scale"), "{e}");
    let set = r#"{"normalTexture":{"index":0,"texCoord":2}}"#;
    let e = load(d, "set.gltf", q, Some(set), "").map(drop).unwrap_err();
    assert!(e.contains("materials[0].normalTexture.texCoord"), "{e}");
    // A normal texture reading other coordinates than the base colour's.
    let mixed = r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}},"normalTexture":{"index":0,"texCoord":1}}"#;
    let e = load(d, "mixed.gltf", q, Some(mixed), "").map(drop).unwrap_err();
    assert!(e.contains("materials[0].normalTexture: reads TEXCOORD_1"), "{e}");
}

#[test]
fn a_tangent_of_the_wrong_type_or_count_is_one_line_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let material = r#"{"normalTexture":{"index":0}}"#;
    // The TANGENT accessor written as VEC3, as VEC4 of 3 elements, and with w = 0.
    let write = |name: &str, ty: &str, count: usize, w: f32| {
        let mut doc = Doc::default();
        let p = doc.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]);
        let n = doc.vec3(&[[0.0, 0.0, 1.0]; 3]);
        let uv = doc.vec2(&[[0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]);
        let b: Vec<u8> = [[1.0f32, 0.0, 0.0, w]; 3].iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let t = doc.accessor(&b, count, ty, 5126);
        strata::image_io::write_srgb8(&d.join("n.png"), 1, 1, &TEXEL).unwrap();
        let rest = format!(
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p},"NORMAL":{n},"TEXCOORD_0":{uv},"TANGENT":{t}}},"material":0}}]}}],
              "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0,
              "materials":[{material}],"textures":[{{"source":0}}],"images":[{{"uri":"n.png"}}]"#
        );
        std::fs::write(d.join(name), doc.gltf(&rest)).unwrap();
        let text = format!("[camera]\nfrom = [0, 0, 3]\nto = [0, 0, 0]\nfov = 40\n[[shapes]]\ntype = \"gltf\"\nfile = \"{name}\"\n");
        scene::parse(&text, &d.join("scene.toml"), d).map(drop).map_err(|e| chain(&e))
    };
    for (name, ty, count, w, want) in [
        ("vec3.gltf", "VEC3", 4, 1.0, "is Vec3 of F32; expected Vec4"),
        ("count.gltf", "VEC4", 2, 1.0, "2 tangents for 3 positions"),
        ("w.gltf", "VEC4", 3, 0.0, "tangent 0 is not finite or its w (handedness) is 0"),
    ] {
        let e = write(name, ty, count, w).unwrap_err();
        assert!(e.contains("shapes[0].file: cannot load") && e.contains(name), "{e}");
        assert!(e.contains("meshes[0].primitives[0].attributes.TANGENT") && e.contains(want), "{name}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
}
