//! glTF texture coordinates: `texCoord` 1 (`TEXCOORD_1`) and `KHR_texture_transform` (offset,
//! rotation, scale and its `texCoord` override) on every texture Strata reads, checked by hand:
//! a 4 × 4 image of four coloured 2 × 2 quadrants, known transforms, and the colour the base
//! colour and emission textures give at known points of the quad (where the bilinear lookup
//! is a pure quadrant colour); bad values are one line naming the glTF path.

use std::path::Path;

use glam::{Vec2, Vec3};
use strata::scene::{self, LoadedScene};

use crate::gltf::{chain, Doc};

/// The quadrants' linear colours: top-left, top-right, bottom-left, bottom-right of the image.
const QUADRANTS: [[f32; 3]; 4] = [[0.8, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.1, 0.8], [0.6, 0.6, 0.6]];

/// The quadrant colour glTF's `(u', v')` (origin at the image's top-left) sees, where the 4 × 4
/// image's clamped bilinear lookup is pure: within `[0, 3/8]` or `[5/8, 1]` on both axes.
fn quadrant(u: f32, v: f32) -> Vec3 {
    let pure = |x: f32| (0.0..=0.375).contains(&x) || (0.625..=1.0).contains(&x);
    assert!(pure(u) && pure(v), "the test's point ({u}, {v}) is not where a quadrant is pure");
    Vec3::from(QUADRANTS[2 * (v > 0.5) as usize + (u > 0.5) as usize])
}

/// Writes a glTF file with one quad per material of `materials` (JSON objects), each with
/// `TEXCOORD_0` all at `(0.9, 0.9)` (a decoy) and `TEXCOORD_1` at the corners `(0, 0)`,
/// `(1, 0)`, `(1, 1)`, `(0, 1)`, and the quadrant image as `images[0]` with a clamping sampler;
/// loads it as the only shape of a scene.
fn quads(d: &Path, name: &str, materials: &[String], extra: &str) -> Result<LoadedScene, String> {
    use strata::image_io::{write_image, Image};
    let mut image = Image::rgb(4, 4);
    for y in 0..4 {
        for x in 0..4 {
            let q = QUADRANTS[2 * (y / 2) + x / 2];
            image.pixels[3 * (4 * y + x)..3 * (4 * y + x) + 3].copy_from_slice(&q);
        }
    }
    write_image(&d.join("quadrants.png"), &image).unwrap();
    let png = std::fs::read(d.join("quadrants.png")).unwrap();
    let mut doc = Doc::default();
    let decoy = doc.vec2(&[[0.9, 0.9]; 4]);
    let corners = doc.vec2(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
    let i = doc.u16s(&[0, 1, 2, 0, 2, 3]);
    let view = doc.accessor(&png, png.len(), "SCALAR", 5121);
    let mut prims = Vec::new();
    for k in 0..materials.len() {
        let y = k as f32;
        let p = doc.vec3(&[[0.0, y, 0.0], [1.0, y, 0.0], [1.0, y, 1.0], [0.0, y, 1.0]]);
        prims.push(format!(
            r#"{{"attributes":{{"POSITION":{p},"TEXCOORD_0":{decoy},"TEXCOORD_1":{corners}}},"indices":{i},"material":{k}}}"#
        ));
    }
    let rest = format!(
        r#""meshes":[{{"primitives":[{}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0,
          "materials":[{}],"textures":[{{"source":0,"sampler":0}}],"samplers":[{{"wrapS":33071,"wrapT":33071}}],
          "images":[{{"bufferView":{view},"mimeType":"image/png"}}],
          "extensionsUsed":["KHR_texture_transform"]{extra}"#,
        prims.join(","),
        materials.join(",")
    );
    std::fs::write(d.join(name), doc.gltf(&rest)).unwrap();
    let text = format!(
        "[camera]\nfrom = [0.5, 5, 3]\nto = [0.5, 0, 0.5]\nfov = 40\n[[shapes]]\ntype = \"gltf\"\nfile = \"{name}\"\n"
    );
    scene::parse(&text, &d.join("scene.toml"), d).map_err(|e| chain(&e))
}

/// Strata's texture coordinates at the point of object `object`'s quad whose `TEXCOORD_1` is
/// `(s, t)`: triangle 0 `(v0, v1, v2)` holds `s ≥ t` (barycentrics `(s − t, t)`), triangle 1
/// `(v0, v2, v3)` the rest (`(s, t − s)`).
fn uv_at(scene: &LoadedScene, object: usize, s: f32, t: f32) -> Vec2 {
    let mesh = scene.world.geometry.meshes.get(object as u32);
    if s >= t {
        mesh.uv_at(0, s - t, t)
    } else {
        mesh.uv_at(1, s, t - s)
    }
}

/// The base colour (and, for an emitting material, the emission) of object `object` at
/// `TEXCOORD_1 = (s, t)`.
fn colours_at(scene: &LoadedScene, object: usize, s: f32, t: f32) -> (Vec3, Vec3) {
    let uv = uv_at(scene, object, s, t);
    let m = scene.world.material(object as u32);
    let strata::material::Bsdf::MetallicRoughness(b) = m.bsdf_at(uv) else { panic!("not pbr") };
    (b.base_color, m.emitted(Vec3::Y, Vec3::Y, uv))
}

#[test]
fn texcoord_1_and_texture_transforms_put_the_texels_where_the_extension_says() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tex = |ext: &str| format!(r#"{{"index":0{ext}}}"#);
    // Material 0: texCoord 1 through the transform's override (textureInfo says 0), rotation
    // π/2 and offset (0, 1): u' = v, v' = 1 − u, on the base colour and the emission alike.
    let rotated =
        r#","extensions":{"KHR_texture_transform":{"offset":[0,1],"rotation":1.5707963,"texCoord":1}}"#;
    // Material 1: texCoord 1 in textureInfo, scale 0.5 and offset (0.5, 0): u' = u/2 + 1/2,
    // v' = v/2 (the top-right quadrant).
    let scaled =
        r#","texCoord":1,"extensions":{"KHR_texture_transform":{"offset":[0.5,0],"scale":[0.5,0.5]}}"#;
    // Material 2: texCoord 1 alone (no transform).
    let materials = [
        format!(
            r#"{{"pbrMetallicRoughness":{{"baseColorTexture":{}}},"emissiveFactor":[1,1,1],"emissiveTexture":{}}}"#,
            tex(rotated),
            tex(rotated)
        ),
        format!(r#"{{"pbrMetallicRoughness":{{"baseColorTexture":{}}}}}"#, tex(scaled)),
        format!(r#"{{"pbrMetallicRoughness":{{"baseColorTexture":{}}}}}"#, tex(r#","texCoord":1"#)),
    ];
    let s = quads(d, "uv.gltf", &materials, "").unwrap();
    assert_eq!(s.world.object_materials.len(), 3);
    let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 0.01;
    // (s, t) → (u', v') by hand for each material.
    let rotate = |s: f32, t: f32| (t, 1.0 - s);
    let scale = |s: f32, t: f32| (0.5 * s + 0.5, 0.5 * t);
    let plain = |s: f32, t: f32| (s, t);
    let points = [(0.1, 0.1), (0.9, 0.1), (0.1, 0.9), (0.9, 0.8), (0.2, 0.7), (0.7, 0.25)];
    let mut compared = 0;
    for (object, map) in [(0usize, &rotate as &dyn Fn(f32, f32) -> (f32, f32)), (1, &scale), (2, &plain)] {
        for &(u, v) in &points {
            let (mu, mv) = map(u, v);
            // Material 1's image window starts at u' = 1/2: keep its points in pure texels.
            if !(0.0..=0.375).contains(&mu) && !(0.625..=1.0).contains(&mu) {
                continue;
            }
            if !(0.0..=0.375).contains(&mv) && !(0.625..=1.0).contains(&mv) {
                continue;
            }
            let want = quadrant(mu, mv);
            let (base, emitted) = colours_at(&s, object, u, v);
            assert!(close(base, want), "material {object} at ({u}, {v}) → ({mu}, {mv}): {base} vs {want}");
            if object == 0 {
                assert!(close(emitted, want), "emission at ({u}, {v}): {emitted} vs {want}");
            }
            compared += 1;
        }
    }
    // 6 points rotated, 2 scaled (the others fall on the blend between texels), 6 plain.
    assert_eq!(compared, 14);
    // Spot checks written out: material 0 at TEXCOORD_1 (0.9, 0.1) sees (0.1, 0.1), the red
    // top-left (a rotation the other way, u' = −v, v' = 1 + u, would clamp to the blue
    // bottom-left there); at (0.1, 0.1) it sees (0.1, 0.9), the blue bottom-left.
    assert!(close(colours_at(&s, 0, 0.9, 0.1).0, Vec3::from(QUADRANTS[0])));
    assert!(close(colours_at(&s, 0, 0.1, 0.1).0, Vec3::from(QUADRANTS[2])));
    // Material 1 is green (the top-right quadrant) where it is pure.
    assert!(close(colours_at(&s, 1, 0.5, 0.5).0, Vec3::from(QUADRANTS[1])));
}

#[test]
fn bad_texture_coordinates_are_one_line_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        (
            r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0,"texCoord":2}}}"#.to_string(),
            "",
            "materials[0].pbrMetallicRoughness.baseColorTexture.texCoord",
        ),
        (
            r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"texCoord":3}}}}}"#.to_string(),
            "",
            "baseColorTexture.extensions.KHR_texture_transform.texCoord",
        ),
        (
            // Two textures of one material reading different coordinates.
            r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0},"metallicRoughnessTexture":{"index":0,"texCoord":1}}}"#.to_string(),
            "",
            "materials[0].pbrMetallicRoughness.metallicRoughnessTexture",
        ),
        (
            r#"{"emissiveFactor":[1,1,1],"emissiveTexture":{"index":5}}"#.to_string(),
            "",
            "emissiveTexture",
        ),
    ];
    for (k, (material, extra, want)) in cases.iter().enumerate() {
        let e =
            quads(d, &format!("bad{k}.gltf"), std::slice::from_ref(material), extra).map(drop).unwrap_err();
        assert!(e.contains("shapes[0].file: cannot load") && e.contains(want), "case {k}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
    // A texture reading TEXCOORD_1 on a primitive without it names the primitive's attributes.
    let mut doc = Doc::default();
    let p = doc.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 1.0]]);
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"material":0}}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0,
          "materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0,"texCoord":1}}}}}}],"textures":[{{"source":0}}],"images":[{{"uri":"none.png"}}]"#
    );
    std::fs::write(d.join("no-set.gltf"), doc.gltf(&rest)).unwrap();
    let text = "[camera]\nfrom = [0, 5, 3]\nto = [0, 0, 0]\nfov = 40\n[[shapes]]\ntype = \"gltf\"\nfile = \"no-set.gltf\"\n";
    let e = scene::parse(text, &d.join("scene.toml"), d).map(drop).map_err(|e| chain(&e)).unwrap_err();
    assert!(e.contains("meshes[0].primitives[0].attributes") && e.contains("TEXCOORD_1"), "{e}");
    assert!(!e.contains('\n'), "{e}");
}
