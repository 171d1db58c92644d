//! glTF `alphaMode` (spec §3.9.4, "Alpha Coverage") on hand-written files: a quad whose
//! texture's alpha hides three quarters of it is seen through exactly there, by camera rays
//! and shadow rays, on both backends and both render paths (pixel counts in closed form: the
//! bilinear alpha of a 4 × 1 texture `0, 0, 0, 1` crosses the cutoff 0.5 at `u = 3/4`); the
//! cutoff is inclusive and the alpha is `baseColorFactor.a × COLOR_0.a`; `BLEND` is `MASK` at
//! 0.5 with one warning; a bad `alphaCutoff` is one line naming it.

use std::path::Path;

use glam::Vec3;
use strata::accel::{self, Backend, Ray};
use strata::render::RenderPath;
use strata::scene::{self, LoadedScene};

use crate::gltf::{chain, Doc};
use crate::util;

/// A PNG of 8-bit RGBA `pixels` (`width` per row, rows from the top), encoded here by hand
/// (stored deflate blocks, PNG spec §5, RFC 1950/1951): Strata's image writer writes PNGs
/// without alpha.
fn png_rgba8(width: u32, pixels: &[[u8; 4]]) -> Vec<u8> {
    let crc = |data: &[u8]| {
        let mut c = !0u32;
        for &b in data {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    };
    let height = pixels.len() as u32 / width;
    let mut raw = Vec::new();
    for row in pixels.chunks(width as usize) {
        raw.push(0); // filter: none
        raw.extend(row.iter().flatten());
    }
    let (mut a, mut b) = (1u32, 0u32);
    for &x in &raw {
        a = (a + x as u32) % 65521;
        b = (b + a) % 65521;
    }
    let mut zlib = vec![0x78, 0x01, 0x01];
    let n = raw.len() as u16;
    zlib.extend(n.to_le_bytes());
    zlib.extend((!n).to_le_bytes());
    zlib.extend(&raw);
    zlib.extend(((b << 16) | a).to_be_bytes());
    let mut ihdr = Vec::new();
    ihdr.extend(width.to_be_bytes());
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    for (kind, data) in [(&b"IHDR"[..], ihdr), (&b"IDAT"[..], zlib), (&b"IEND"[..], Vec::new())] {
        out.extend((data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend(&data);
        out.extend(&body);
        out.extend(crc(&body).to_be_bytes());
    }
    out
}

/// A 4 × 1 RGBA PNG, alpha `0, 0, 0, 1` from left to right (grey RGB), as `images[0]`'s view.
fn alpha_png(doc: &mut Doc) -> usize {
    let png =
        png_rgba8(4, &[[128, 128, 128, 0], [128, 128, 128, 0], [128, 128, 128, 0], [128, 128, 128, 255]]);
    doc.accessor(&png, png.len(), "SCALAR", 5121)
}

/// Writes `name`: one quad per entry of `quads` (its four corners, whose texture coordinates
/// are glTF's `(0, 1), (1, 1), (1, 0), (0, 0)`: Strata's `u` runs from the first corner to the
/// second, and an optional `COLOR_0` alpha for all four vertices), with material `k` of
/// `materials` (JSON objects; texture 0 is the alpha PNG, clamped); with `slide`, the node
/// moves from x = −1 to x = 1 over the file's first second (LINEAR).
fn write_quads(
    d: &Path,
    name: &str,
    quads: &[([[f32; 3]; 4], Option<f32>)],
    materials: &[String],
    slide: bool,
) {
    let mut doc = Doc::default();
    let view = alpha_png(&mut doc);
    let uv = doc.vec2(&[[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]);
    let i = doc.u16s(&[0, 1, 2, 0, 2, 3]);
    let mut prims = Vec::new();
    for (k, (corners, alpha)) in quads.iter().enumerate() {
        let p = doc.vec3(corners);
        let color = match alpha {
            None => String::new(),
            Some(a) => {
                let b: Vec<u8> =
                    [1.0, 1.0, 1.0, *a].repeat(4).iter().flat_map(|x: &f32| x.to_le_bytes()).collect();
                format!(r#","COLOR_0":{}"#, doc.accessor(&b, 4, "VEC4", 5126))
            }
        };
        prims.push(format!(
            r#"{{"attributes":{{"POSITION":{p},"TEXCOORD_0":{uv}{color}}},"indices":{i},"material":{k}}}"#
        ));
    }
    let animation = if slide {
        let times: Vec<u8> = [0.0f32, 1.0].iter().flat_map(|x| x.to_le_bytes()).collect();
        let input = doc.accessor(&times, 2, "SCALAR", 5126);
        let values: Vec<u8> =
            [-1.0f32, 0.0, 0.0, 1.0, 0.0, 0.0].iter().flat_map(|x| x.to_le_bytes()).collect();
        let output = doc.accessor(&values, 2, "VEC3", 5126);
        format!(
            r#","animations":[{{"samplers":[{{"input":{input},"output":{output},"interpolation":"LINEAR"}}],"channels":[{{"sampler":0,"target":{{"node":0,"path":"translation"}}}}]}}]"#
        )
    } else {
        String::new()
    };
    let rest = format!(
        r#""meshes":[{{"primitives":[{}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0{animation},
          "materials":[{}],"textures":[{{"source":0,"sampler":0}}],"samplers":[{{"wrapS":33071,"wrapT":33071}}],
          "images":[{{"bufferView":{view},"mimeType":"image/png"}}]"#,
        prims.join(","),
        materials.join(",")
    );
    std::fs::write(d.join(name), doc.gltf(&rest)).unwrap();
}

/// The masked material: the alpha PNG as base colour texture, `alphaMode` `mode`.
fn textured(mode: &str) -> String {
    format!(
        r#"{{"pbrMetallicRoughness":{{"baseColorFactor":[0,0,0,1],"baseColorTexture":{{"index":0}}}},"alphaMode":"{mode}"}}"#
    )
}

fn load(d: &Path, toml: &str) -> Result<LoadedScene, String> {
    scene::parse(toml, &d.join("scene.toml"), d).map_err(|e| chain(&e))
}

/// Renders `scene` on every backend and render path and returns, for each, which of its
/// pixels (row-major) are brighter than half of `bright`.
fn bright_pixels(scene: &mut LoadedScene, bright: f64) -> Vec<(String, Vec<bool>)> {
    let mut out = Vec::new();
    for backend in Backend::ALL {
        for path in [RenderPath::Scalar, RenderPath::Packet] {
            scene.settings.render_path = path;
            let film = util::render(scene, backend);
            out.push((
                format!("{backend} {path}"),
                film.pixels.iter().map(|p| p.mean()[0] > 0.5 * bright).collect(),
            ));
        }
    }
    out
}

/// The pixel grid of a 40 × 40 film over `[-2, 2]²` (0.1 per pixel): pixel `(x, y)`'s centre in
/// the image's right/up coordinates.
fn centre(i: usize) -> (f64, f64) {
    let (x, y) = (i % 40, i / 40);
    (-2.0 + 0.1 * (x as f64 + 0.5), 2.0 - 0.1 * (y as f64 + 0.5))
}

#[test]
fn the_camera_sees_through_a_masked_quad_exactly_where_its_texture_alpha_is_below_the_cutoff() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let corners = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    write_quads(d, "mask.gltf", &[(corners, None)], &[textured("MASK")], false);
    // An emitting backdrop behind the quad, seen directly (depth 1): a pixel is 1 where a
    // camera ray passes the quad, 0 where it stops on it; a box filter and pixel edges on the
    // quad's edges and on the mask's (x = 1/2) make every pixel all one or the other.
    let toml = r#"
[camera]
type = "orthographic"
from = [0, 0, 5]
to = [0, 0, 0]
height = 4
[film]
resolution = [40, 40]
spp = 16
filter = { type = "box" }
[render]
max_depth = 1
[materials.backdrop]
albedo = 0
emission = [1, 1, 1]
[[shapes]]
type = "quad"
material = "backdrop"
vertices = [[-3, -3, -1], [3, -3, -1], [3, 3, -1], [-3, 3, -1]]
[[shapes]]
type = "gltf"
file = "mask.gltf"
"#;
    let mut s = load(d, toml).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    // By hand: the quad's u = (x + 1)/2; alpha(u) = clamp(4u − 2.5, 0, 1) between the last two
    // texel centres (u = 5/8, 7/8), ≥ 0.5 for u ≥ 3/4: the quad stops rays for x ≥ 1/2 only.
    let opaque = |(x, y): (f64, f64)| (0.5..1.0).contains(&x) && y.abs() < 1.0;
    let want: Vec<bool> = (0..1600).map(|i| !opaque(centre(i))).collect();
    assert_eq!(want.iter().filter(|b| !**b).count(), 100, "5 × 20 pixels are the opaque quarter");
    for (what, got) in bright_pixels(&mut s, 1.0) {
        let wrong: Vec<usize> = (0..1600).filter(|&i| got[i] != want[i]).collect();
        assert!(
            wrong.is_empty(),
            "{what}: {} pixels differ from the mask, e.g. {:?}",
            wrong.len(),
            &wrong[..wrong.len().min(8)]
        );
    }
}

#[test]
fn a_masked_occluder_casts_a_shadow_only_where_it_is_opaque() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The quad at height 1 over the floor, u along +x as before.
    let corners = [[-1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, -1.0], [-1.0, 1.0, -1.0]];
    write_quads(d, "occluder.gltf", &[(corners, None)], &[textured("MASK")], false);
    // A light straight down and a camera between the floor and the occluder looking down: the
    // floor (albedo 0.8) is 0.8 · E/π where a shadow ray passes the occluder, 0 where it stops.
    let toml = r#"
[camera]
type = "orthographic"
from = [0, 0.5, 0]
to = [0, 0, 0]
up = [0, 0, -1]
height = 4
[film]
resolution = [40, 40]
spp = 4
filter = { type = "box" }
[render]
integrator = "direct"
[materials.floor]
albedo = 0.8
[[shapes]]
type = "quad"
material = "floor"
vertices = [[-3, 0, 3], [3, 0, 3], [3, 0, -3], [-3, 0, -3]]
[[shapes]]
type = "gltf"
file = "occluder.gltf"
[[lights]]
type = "directional"
direction = [0, -1, 0]
irradiance = [1, 1, 1]
"#;
    let mut s = load(d, toml).unwrap();
    let lit = 0.8 / std::f64::consts::PI;
    // Image right is +x, image up is −z (the camera's up): the shadow is x in [1/2, 1),
    // z in (−1, 1).
    let shadowed = |(x, y): (f64, f64)| (0.5..1.0).contains(&x) && y.abs() < 1.0;
    let want: Vec<bool> = (0..1600).map(|i| !shadowed(centre(i))).collect();
    for backend in Backend::ALL {
        let film = util::render(&s, backend);
        for (i, p) in film.pixels.iter().enumerate() {
            let v = p.mean()[0];
            let truth = if want[i] { lit } else { 0.0 };
            assert!((v - truth).abs() < 1e-5, "{backend}: pixel {i} at {:?} is {v}, want {truth}", centre(i));
        }
    }
    for (what, got) in bright_pixels(&mut s, lit) {
        assert_eq!(got, want, "{what}: the shadow differs from the mask's");
    }
}

/// The quads of the factor test, one per material, 3 apart along x.
fn row(n: usize) -> Vec<[[f32; 3]; 4]> {
    (0..n)
        .map(|k| {
            let x = 3.0 * k as f32;
            [[x - 1.0, -1.0, 0.0], [x + 1.0, -1.0, 0.0], [x + 1.0, 1.0, 0.0], [x - 1.0, 1.0, 0.0]]
        })
        .collect()
}

#[test]
fn the_cutoff_is_inclusive_the_alphas_multiply_and_blend_is_mask_at_one_half() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = |factor: f32, rest: &str| {
        format!(r#"{{"pbrMetallicRoughness":{{"baseColorFactor":[1,1,1,{factor}]}}{rest}}}"#)
    };
    // (material, COLOR_0 alpha, whether the quad is there), each alpha by hand.
    let cases: [(String, Option<f32>, bool); 10] = [
        (m(0.4, r#","alphaMode":"MASK""#), None, false),
        (m(0.5, r#","alphaMode":"MASK""#), None, true),
        (m(0.6, r#","alphaMode":"MASK""#), None, true),
        (m(0.4, r#","alphaMode":"BLEND""#), None, false),
        (m(0.4, r#","alphaMode":"BLEND","alphaCutoff":0.3"#), None, false),
        (m(0.4, r#","alphaMode":"MASK","alphaCutoff":0.3"#), None, true),
        (m(0.0, ""), None, true),
        (m(0.6, r#","alphaMode":"MASK""#), Some(0.8), false),
        (m(0.7, r#","alphaMode":"MASK""#), Some(0.8), true),
        (m(0.4, r#","alphaMode":"MASK","emissiveFactor":[1,1,1]"#), None, true),
    ];
    let quads: Vec<_> = row(cases.len()).into_iter().zip(cases.iter().map(|c| c.1)).collect();
    let materials: Vec<String> = cases.iter().map(|c| c.0.clone()).collect();
    write_quads(d, "factors.gltf", &quads, &materials, false);
    let toml = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[[shapes]]\ntype = \"gltf\"\nfile = \"factors.gltf\"\n";
    let s = load(d, toml).unwrap();
    let blend: Vec<&String> = s.warnings.iter().filter(|w| w.contains("BLEND")).collect();
    assert_eq!(blend.len(), 1, "one BLEND warning: {:?}", s.warnings);
    assert!(
        blend[0].contains("materials[3], materials[4]") && blend[0].contains("MASK at alphaCutoff 0.5"),
        "{}",
        blend[0]
    );
    assert!(
        s.warnings.iter().any(|w| w.contains("materials[9]") && w.contains("emitting")),
        "the emitting mask is warned about: {:?}",
        s.warnings
    );
    // Rays straight at each quad's centre and at a point off it, single and in one batch.
    let rays: Vec<Ray> = (0..cases.len())
        .flat_map(|k| {
            let x = 3.0 * k as f32;
            [Vec3::new(x, 0.0, 5.0), Vec3::new(x + 0.5, -0.7, 5.0)]
        })
        .map(|o| Ray::new(o, Vec3::NEG_Z, 0.5))
        .collect();
    let want: Vec<bool> = cases.iter().flat_map(|c| [c.2, c.2]).collect();
    for backend in Backend::ALL {
        let accel = accel::build(backend, &s.world.geometry).unwrap();
        let n = rays.len();
        let (mut hits, mut occluded) = (vec![None; n], vec![false; n]);
        accel.intersect_batch(&rays, &vec![true; n], &mut hits);
        accel.occluded_batch(&rays, &vec![true; n], &mut occluded);
        for (i, ray) in rays.iter().enumerate() {
            let k = i / 2;
            assert_eq!(accel.intersect(ray).is_some(), want[i], "{backend}: material {k}, ray {i}");
            assert_eq!(accel.occluded(ray), want[i], "{backend}: material {k}, ray {i} (occluded)");
            assert_eq!(hits[i].is_some(), want[i], "{backend}: material {k}, ray {i} (batch)");
            assert_eq!(occluded[i], want[i], "{backend}: material {k}, ray {i} (batch occluded)");
        }
    }
}

#[test]
fn a_bad_alpha_cutoff_or_factor_is_one_line_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        (r#"{"alphaMode":"MASK","alphaCutoff":-0.5}"#, "materials[0].alphaCutoff"),
        (r#"{"alphaMode":"MASK","alphaCutoff":-1e-9}"#, "materials[0].alphaCutoff"),
        (
            r#"{"alphaMode":"MASK","pbrMetallicRoughness":{"baseColorFactor":[1,1,1,1.5]}}"#,
            "materials[0].pbrMetallicRoughness.baseColorFactor",
        ),
    ];
    for (k, (material, path)) in cases.iter().enumerate() {
        let name = format!("bad{k}.gltf");
        write_quads(d, &name, &[(row(1)[0], None)], &[material.to_string()], false);
        let toml = format!("[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[[shapes]]\ntype = \"gltf\"\nfile = \"{name}\"\n");
        let Err(e) = load(d, &toml) else { panic!("{material}: a bad alpha accepted") };
        assert!(e.contains(path) && e.contains(&name) && !e.contains('\n'), "{material}: {e}");
    }
    // An OPAQUE material's alpha is not read: any cutoff is ignored, as the spec says.
    write_quads(d, "opaque.gltf", &[(row(1)[0], None)], &[r#"{"alphaCutoff":-0.5}"#.to_string()], false);
    let toml = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[[shapes]]\ntype = \"gltf\"\nfile = \"opaque.gltf\"\n";
    load(d, toml).unwrap();
}

#[test]
fn embree_and_obvhs_agree_on_a_moving_masked_gltf_quad() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let corners = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    write_quads(d, "slide.gltf", &[(corners, None)], &[textured("MASK")], true);
    // The sliding masked quad between an emitting backdrop and the camera, over a floor it
    // shadows: camera, bounce and shadow rays all meet the mask, in packets on Embree (the
    // default render path) and one at a time on obvhs, from the same samples (`strata ab`).
    let toml = r#"
[camera]
from = [0, 0.5, 5]
to = [0, 0, 0]
fov = 45
[film]
resolution = [48, 36]
spp = 16
[render]
max_depth = 3
[materials.backdrop]
albedo = 0
emission = [2, 2, 2]
[materials.floor]
albedo = 0.7
[[shapes]]
type = "quad"
material = "backdrop"
vertices = [[-4, -1.5, -1], [4, -1.5, -1], [4, 3, -1], [-4, 3, -1]]
[[shapes]]
type = "quad"
material = "floor"
vertices = [[-4, -1.5, 4], [4, -1.5, 4], [4, -1.5, -1], [-4, -1.5, -1]]
[[shapes]]
type = "gltf"
file = "slide.gltf"
time = 0
shutter_seconds = 1
"#;
    let s = load(d, toml).unwrap();
    let g = &s.world.geometry;
    let masked = |o: &strata::geometry::Object| {
        o.mesh_id().is_some_and(|m| g.meshes.get(m).alpha_mask().is_some())
            && matches!(o.placement, strata::geometry::Placement::Instance(_))
    };
    assert_eq!(g.objects.iter().filter(|o| masked(o)).count(), 1, "one moving, masked quad");
    let p = util::paired_ab(&s);
    assert_eq!(p.invalid_pairs, 0);
    let c = strata::compare::compare_paired(&p);
    eprintln!("moving masked quad: {c:?}");
    assert!(
        c.differing_pixels_percent <= strata::compare::DEFAULT_TOLERANCE_PERCENT,
        "{}% of pixels differ beyond noise",
        c.differing_pixels_percent
    );
}

#[test]
fn a_textures_colour_is_read_straight_where_its_alpha_is_below_one() {
    // PNG and glTF store straight (unassociated) alpha: the RGB of a texel with alpha 0 is its
    // colour, not black (OpenImageIO's default would premultiply it).
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let material = r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}"#.to_string();
    write_quads(d, "straight.gltf", &[(row(1)[0], None)], &[material], false);
    let toml = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[[shapes]]\ntype = \"gltf\"\nfile = \"straight.gltf\"\n";
    let s = load(d, toml).unwrap();
    let srgb = |c: f64| if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) };
    let want = srgb(128.0 / 255.0);
    // u = 0.1: the first texel alone (clamped), alpha 0; u = 0.9: the last, alpha 1.
    for u in [0.1, 0.9] {
        let strata::material::Bsdf::MetallicRoughness(b) =
            s.world.material(0).bsdf_at(glam::Vec2::new(u, 0.5))
        else {
            panic!("not pbr")
        };
        assert!((b.base_color.x as f64 - want).abs() < 1e-4, "u = {u}: {} vs {want}", b.base_color);
    }
}
