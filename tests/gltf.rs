//! glTF geometry import (`type = "gltf"`), on files the tests write (JSON with a base64 `data:`
//! buffer, an external `.bin`, or packed as `.glb`): nested TRS and matrix transforms give
//! the world positions computed by hand; strips and fans become the spec's triangles; a mirroring
//! node keeps the front side; the same quad as a TOML quad and as glTF (all three packings)
//! renders the identical image on both backends; damaged files give one line naming the file
//! and the glTF element.

use std::fmt::Write as _;
use std::path::Path;

use base64::Engine as _;
use glam::Vec3;
use strata::accel::Backend;
use strata::scene::{self, LoadedScene};

use crate::util;

/// A glTF document being written: one buffer, one view per accessor.
#[derive(Default)]
pub(crate) struct Doc {
    bin: Vec<u8>,
    views: Vec<String>,
    accessors: Vec<String>,
}

impl Doc {
    /// Adds an accessor of `count` elements of `ty` (`"VEC3"`, ...) and `component` (5126
    /// float, 5123 ushort, ...) over `bytes`; returns its index.
    pub(crate) fn accessor(&mut self, bytes: &[u8], count: usize, ty: &str, component: u32) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let i = self.views.len();
        self.views.push(format!(
            r#"{{"buffer":0,"byteOffset":{},"byteLength":{}}}"#,
            self.bin.len(),
            bytes.len()
        ));
        self.bin.extend(bytes);
        self.accessors.push(format!(
            r#"{{"bufferView":{i},"count":{count},"type":"{ty}","componentType":{component}}}"#
        ));
        i
    }
    pub(crate) fn vec3(&mut self, v: &[[f32; 3]]) -> usize {
        let b: Vec<u8> = v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let i = self.accessor(&b, v.len(), "VEC3", 5126);
        // POSITION accessors must carry their bounds (the spec; the gltf crate checks it).
        let (lo, hi) = v.iter().fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), p| {
            ([0, 1, 2].map(|k| lo[k].min(p[k])), [0, 1, 2].map(|k| hi[k].max(p[k])))
        });
        let a = self.accessors[i].trim_end_matches('}').to_string();
        self.accessors[i] = format!(r#"{a},"min":{lo:?},"max":{hi:?}}}"#);
        i
    }
    pub(crate) fn vec2(&mut self, v: &[[f32; 2]]) -> usize {
        let b: Vec<u8> = v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        self.accessor(&b, v.len(), "VEC2", 5126)
    }
    pub(crate) fn u16s(&mut self, v: &[u16]) -> usize {
        let b: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.accessor(&b, v.len(), "SCALAR", 5123)
    }
    /// The JSON with `rest` (the `meshes`, `nodes`, `scenes` members) and the buffer as `uri`
    /// (`None`: the GLB BIN chunk).
    fn json(&self, rest: &str, uri: Option<&str>) -> String {
        let uri = uri.map_or(String::new(), |u| format!(r#","uri":"{u}""#));
        format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{}{uri}}}],"bufferViews":[{}],"accessors":[{}],{rest}}}"#,
            self.bin.len(),
            self.views.join(","),
            self.accessors.join(",")
        )
    }
    fn data_uri(&self) -> String {
        format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.bin)
        )
    }
    /// The `.gltf` text with an embedded buffer.
    pub(crate) fn gltf(&self, rest: &str) -> String {
        self.json(rest, Some(&self.data_uri()))
    }
    /// The `.glb` bytes.
    pub(crate) fn glb(&self, rest: &str) -> Vec<u8> {
        let mut json = self.json(rest, None).into_bytes();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let mut bin = self.bin.clone();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let mut out = b"glTF".to_vec();
        out.extend(2u32.to_le_bytes());
        out.extend(((12 + 8 + json.len() + 8 + bin.len()) as u32).to_le_bytes());
        out.extend((json.len() as u32).to_le_bytes());
        out.extend(b"JSON");
        out.extend(json);
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(bin);
        out
    }
}

const SCENE: &str = r#"
[camera]
from = [0, 3, 4]
to = [0, 0, 0]
fov = 40
[film]
resolution = [40, 30]
spp = 4
[render]
max_depth = 3
[materials.m]
albedo = { checker = { a = [0.8, 0.2, 0.1], b = [0.1, 0.6, 0.8], scale = 5 } }
[materials.light]
albedo = 0
emission = [4, 4, 4]
[[shapes]]
type = "quad"
material = "light"
vertices = [[-1, 4, -1], [1, 4, -1], [1, 4, 1], [-1, 4, 1]]
"#;

fn with_shape(dir: &Path, shape: &str) -> Result<LoadedScene, scene::SceneError> {
    scene::parse(&format!("{SCENE}[[shapes]]\nmaterial = \"m\"\n{shape}"), &dir.join("scene.toml"), dir)
}

fn gltf_scene(dir: &Path, file: &str) -> Result<LoadedScene, scene::SceneError> {
    with_shape(dir, &format!("type = \"gltf\"\nfile = \"{file}\"\n"))
}

/// The whole error chain on one line, as the command line prints it.
pub(crate) fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(c) = src {
        write!(s, ": {c}").unwrap();
        src = c.source();
    }
    s
}

const QUAD: [[f32; 3]; 4] = [[-1.5, 0.0, 1.5], [1.5, 0.0, 1.5], [1.5, 0.0, -1.5], [-1.5, 0.0, -1.5]];

fn quad_doc() -> (Doc, String) {
    let mut d = Doc::default();
    let p = d.vec3(&QUAD);
    let t = d.vec2(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
    let i = d.u16s(&[0, 1, 2, 0, 2, 3]);
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p},"TEXCOORD_0":{t}}},"indices":{i}}}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0"#
    );
    (d, rest)
}

#[test]
fn a_gltf_quad_renders_as_the_toml_quad_in_every_packing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (doc, rest) = quad_doc();
    std::fs::write(d.join("embedded.gltf"), doc.gltf(&rest)).unwrap();
    std::fs::write(d.join("quad.glb"), doc.glb(&rest)).unwrap();
    std::fs::write(d.join("quad data.bin"), &doc.bin).unwrap();
    std::fs::write(d.join("external.gltf"), doc.json(&rest, Some("quad%20data.bin"))).unwrap();
    let v: Vec<String> = QUAD.iter().map(|p| format!("{p:?}")).collect();
    let toml = with_shape(d, &format!("type = \"quad\"\nvertices = [{}]\n", v.join(", "))).unwrap();
    for b in [Backend::Embree, Backend::Bvh] {
        let want = util::render(&toml, b);
        assert!(want.pixels.iter().any(|p| p.mean()[0] > 0.05), "the quad is lit and seen");
        for file in ["embedded.gltf", "quad.glb", "external.gltf"] {
            let s = gltf_scene(d, file).unwrap_or_else(|e| panic!("{file}: {}", chain(&e)));
            assert_eq!(s.world.geometry.meshes.get(1).to_mesh().len(), 2, "{file}");
            assert!(util::render(&s, b) == want, "{file} on {b:?}: not the TOML quad's image");
        }
    }
    let s = gltf_scene(d, "external.gltf").unwrap();
    assert!(s.world.files.iter().any(|f| f.ends_with("quad data.bin")), "{:?}", s.world.files);
}

#[test]
fn node_transforms_nest_and_strips_fans_and_mirrors_give_the_specs_triangles() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut doc = Doc::default();
    let tri = doc.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let four = doc.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]]);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    // Root: translate (1, 2, 3) · rotate 90° about y · scale 2; its child: a matrix that
    // translates by (0, 0, 1) (column-major), holding the triangle. A second root: a strip
    // (mode 5), a fan (mode 6) and, mirrored by scale (-1, 1, 1), the triangle again.
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{tri}}}}}]}},
            {{"primitives":[{{"attributes":{{"POSITION":{four}}},"mode":5}},{{"attributes":{{"POSITION":{four}}},"mode":6}}]}}],
          "nodes":[{{"translation":[1,2,3],"rotation":[0,{h},0,{h}],"scale":[2,2,2],"children":[1]}},
                   {{"matrix":[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1],"mesh":0}},
                   {{"translation":[0,0,-10],"mesh":1,"children":[3]}},
                   {{"scale":[-1,1,1],"mesh":0}}],
          "scenes":[{{"nodes":[0,2]}}]"#
    );
    std::fs::write(d.join("h.gltf"), doc.gltf(&rest)).unwrap();
    let s = gltf_scene(d, "h.gltf").unwrap_or_else(|e| panic!("{}", chain(&e)));
    let m = &s.world.geometry.meshes.get(1).to_mesh();
    let corners: Vec<[Vec3; 3]> = m.indices.iter().map(|t| t.map(|i| m.positions[0][i as usize])).collect();
    // By hand: p ↦ T(1,2,3) R_y(90°) S(2) (p + (0,0,1)), with R_y(90°)(x, y, z) = (z, y, −x).
    let nested = [Vec3::new(3.0, 2.0, 3.0), Vec3::new(3.0, 2.0, 1.0), Vec3::new(3.0, 4.0, 3.0)];
    // Strip (v0,v1,v2), (v1,v3,v2); fan (v0,v1,v2), (v0,v2,v3); all at z = −10.
    let q = |x: f32, y: f32| Vec3::new(x, y, -10.0);
    let strip = [[q(0., 0.), q(1., 0.), q(0., 1.)], [q(1., 0.), q(1., 1.), q(0., 1.)]];
    let fan = [[q(0., 0.), q(1., 0.), q(0., 1.)], [q(0., 0.), q(0., 1.), q(1., 1.)]];
    // Mirrored: x negated, and the winding reversed to keep the front side (+z) the front.
    let mirrored = [q(0., 0.), q(0., 1.), q(-1., 0.)];
    let want: Vec<[Vec3; 3]> = [nested].into_iter().chain(strip).chain(fan).chain([mirrored]).collect();
    assert_eq!(corners.len(), want.len());
    for (k, (got, want)) in corners.iter().zip(&want).enumerate() {
        for (g, w) in got.iter().zip(want) {
            assert!((*g - *w).abs().max_element() < 1e-5, "triangle {k}: {got:?}, want {want:?}");
        }
    }
    // The winding: the first triangle's front side is R_y(90°)·(+z) = +x, the mirrored one +z.
    let normal = |t: &[Vec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]).normalize();
    assert!(normal(&corners[0]).dot(Vec3::X) > 0.999);
    assert!(normal(&corners[5]).dot(Vec3::Z) > 0.999, "{:?}", normal(&corners[5]));
    // No NORMAL: flat (the loader's shading normals are none, the geometric ones are used).
    assert!(m.normals.is_none());
}

#[test]
fn damaged_gltf_files_give_one_line_naming_the_file_and_the_element() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (doc, rest) = quad_doc();
    let good = doc.gltf(&rest);
    let glb = doc.glb(&rest);
    let prim = "meshes[0].primitives[0]";
    // An animation with one channel, targeting `node`'s `path`, as the document's first key.
    let animation = |node: usize, path: &str| {
        format!(
            r#"{{"animations":[{{"channels":[{{"sampler":0,"target":{{"node":{node},"path":"{path}"}}}}],"samplers":[{{"input":0,"output":0}}]}}],"#
        )
    };
    let cases: Vec<(&str, Vec<u8>, String)> = vec![
        ("truncated.glb", glb[..glb.len() - 10].to_vec(), "not a valid glTF file".into()),
        ("json.gltf", good.as_bytes()[..good.len() / 2].to_vec(), "not a valid glTF file".into()),
        (
            "missing.gltf",
            doc.json(&rest, Some("gone.bin")).into_bytes(),
            format!("buffers[0].uri: cannot read {}", d.join("gone.bin").display()),
        ),
        (
            "past.gltf",
            good.replace(r#""count":4,"type":"VEC3""#, r#""count":5,"type":"VEC3""#).into_bytes(),
            format!("{prim}.attributes.POSITION (accessors[0]): runs past the end of bufferViews[0]"),
        ),
        (
            "short.gltf",
            doc.json(&rest, Some("data:application/octet-stream;base64,AAAA")).into_bytes(),
            "buffers[0]: byteLength is".into(),
        ),
        (
            "index.gltf",
            {
                let mut d2 = Doc::default();
                let p = d2.vec3(&QUAD);
                let i = d2.u16s(&[0, 1, 2, 0, 2, 7]);
                d2.gltf(&format!(
                    r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"indices":{i}}}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]"#
                ))
                .into_bytes()
            },
            format!("{prim}.indices: index 7 is past the last vertex (3)"),
        ),
        (
            "points.gltf",
            good.replace(r#""indices":2"#, r#""indices":2,"mode":0"#).into_bytes(),
            format!("{prim}.mode: Points is not a surface"),
        ),
        (
            "nan.gltf",
            {
                let mut d2 = Doc::default();
                let p = d2.vec3(&[[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]]);
                d2.gltf(&format!(
                    r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}}}}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]"#
                ))
                .into_bytes()
            },
            format!("{prim}.attributes.POSITION: vertex 1 is not finite"),
        ),
        (
            "required.gltf",
            good.replacen('{', r#"{"extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"],"#, 1)
                .into_bytes(),
            r#"extensionsRequired[0] = "KHR_draco_mesh_compression": Unsupported extension"#.into(),
        ),
        ("bad-mesh.gltf", good.replace(r#""nodes":[{"mesh":0}]"#, r#""nodes":[{"mesh":3}]"#).into_bytes(), "nodes[0].mesh".into()),
        // gltf-json's own validation panicked on this one (a POSITION accessor that does not
        // exist), found by `make fuzz` flipping a bit of scenes/imports/stack.glb.
        (
            "no-accessor.gltf",
            good.replace(r#""POSITION":0"#, r#""POSITION":9"#).into_bytes(),
            format!("{prim}: accessor 9 does not exist"),
        ),
        // The `gltf` crate unwraps these three and its validation lets them through (found by
        // `make fuzz` flipping bits of Blender's scene.glb and scenes/gltf-motion/spinner.glb).
        (
            "no-mime.gltf",
            good.replacen('{', r#"{"images":[{"bufferView":0}],"#, 1).into_bytes(),
            "images[0].mimeType: is missing".into(),
        ),
        (
            "bad-path.gltf",
            good.replacen('{', &animation(0, "translatiom"), 1).into_bytes(),
            "animations[0].channels[0].target.path: is not translation".into(),
        ),
        (
            "bad-target.gltf",
            good.replacen('{', &animation(5, "translation"), 1).into_bytes(),
            "animations[0].channels[0].target.node: node 5 does not exist".into(),
        ),
    ];
    for (file, bytes, want) in cases {
        std::fs::write(d.join(file), &bytes).unwrap();
        let e = gltf_scene(d, file).map(drop).expect_err(file);
        let line = chain(&e);
        assert!(!line.contains('\n'), "{line}");
        assert!(line.contains(&format!("shapes[1].file: cannot load {}", d.join(file).display())), "{line}");
        assert!(line.contains(&want), "{file}: {line}\nwant {want}");
    }
}

#[test]
fn gltf_cameras_are_placed_by_their_nodes_and_frame_as_their_projection_says() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (doc, _) = quad_doc();
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let yfov = 0.6f32;
    // A parent turned 90° about y holds the perspective camera 5 units down its +z: the camera is
    // at R_y(90°)(0, 0, 5) = (5, 0, 0), looking down R_y(90°)(−z) = −x. A second, orthographic
    // camera (ymag 1.5) at the root, at (0, 0, 3), looking down −z.
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":2}}]}}],
          "cameras":[{{"name":"persp","type":"perspective","perspective":{{"yfov":{yfov},"znear":0.1}}}},
                     {{"name":"ortho","type":"orthographic","orthographic":{{"xmag":2,"ymag":1.5,"znear":0.1,"zfar":100}}}}],
          "nodes":[{{"mesh":0}},{{"rotation":[0,{h},0,{h}],"children":[2]}},{{"translation":[0,0,5],"camera":0}},
                   {{"translation":[0,0,3],"camera":1}}],
          "scenes":[{{"nodes":[0,1,3]}}]"#
    );
    std::fs::write(d.join("cams.gltf"), doc.gltf(&rest)).unwrap();
    let with_camera = |camera: &str| {
        let text = SCENE.replacen("[camera]\nfrom = [0, 3, 4]\nto = [0, 0, 0]\nfov = 40\n", camera, 1);
        scene::parse(&text, &d.join("scene.toml"), d).map_err(|e| chain(&e))
    };
    let (w, hgt) = (40.0f32, 30.0f32);
    let ray = |s: &LoadedScene, x: f32, y: f32| {
        s.world.camera.generate_ray(glam::Vec2::new(x, y), glam::Vec2::ZERO, 0.0)
    };
    for select in ["", "name = \"persp\"\n", "index = 0\n"] {
        let s = with_camera(&format!("[camera]\ntype = \"gltf\"\nfile = \"cams.gltf\"\n{select}")).unwrap();
        let centre = ray(&s, w / 2.0, hgt / 2.0);
        assert!((centre.o - Vec3::new(5.0, 0.0, 0.0)).length() < 1e-5, "{select}: {:?}", centre.o);
        assert!(centre.d.normalize().dot(Vec3::NEG_X) > 1.0 - 1e-6, "{select}: {:?}", centre.d);
        // The top edge's centre is yfov/2 above the view direction, towards +y.
        let top = ray(&s, w / 2.0, 0.0).d.normalize();
        assert!((top.y.asin() - yfov / 2.0).abs() < 1e-5, "{select}: {top:?}");
        // The same as a TOML pinhole camera from (5, 0, 0) to the origin with fov = yfov.
        let toml = with_camera(&format!(
            "[camera]\nfrom = [5, 0, 0]\nto = [0, 0, 0]\nfov = {}\n",
            yfov.to_degrees()
        ))
        .unwrap();
        for (x, y) in [(0.0, 0.0), (w, 0.0), (0.0, hgt), (w, hgt), (13.0, 7.0)] {
            let (a, b) = (ray(&s, x, y), ray(&toml, x, y));
            assert!((a.d.normalize() - b.d.normalize()).length() < 1e-5, "({x}, {y})");
        }
    }
    let s = with_camera("[camera]\ntype = \"gltf\"\nfile = \"cams.gltf\"\nname = \"ortho\"\n").unwrap();
    let (top, bottom) = (ray(&s, w / 2.0, 0.0), ray(&s, w / 2.0, hgt));
    assert!((top.o - bottom.o - Vec3::new(0.0, 3.0, 0.0)).length() < 1e-5, "{top:?} {bottom:?}");
    assert!(top.d.normalize().dot(Vec3::NEG_Z) > 1.0 - 1e-6);
    assert!((ray(&s, w / 2.0, hgt / 2.0).o - Vec3::new(0.0, 0.0, 3.0)).length() < 1e-5);
    // Bad selections: one line naming the element.
    for (select, want) in [
        ("name = \"nope\"\n", "cameras: no camera is named \"nope\""),
        ("index = 5\n", "cameras[5]: the file has 2 cameras"),
        ("from = [1, 2, 3]\n", "camera: a glTF camera is placed by its node"),
    ] {
        let e =
            with_camera(&format!("[camera]\ntype = \"gltf\"\nfile = \"cams.gltf\"\n{select}")).unwrap_err();
        assert!(e.contains(want) && !e.contains('\n'), "{e}");
    }
}

/// The floor scene's radiance (red) leaving the white floor at `x`, lit by the `KHR_lights_punctual`
/// lights of a glTF file with `lights` (the extension's JSON array) placed by `nodes`.
fn floor_lit_by(d: &Path, name: &str, lights: &str, nodes: &str) -> Result<LoadedScene, String> {
    let (doc, _) = quad_doc();
    let nodes_list: Vec<String> =
        (0..nodes.matches("KHR_lights_punctual").count()).map(|i| i.to_string()).collect();
    let rest = format!(
        r#""extensionsUsed":["KHR_lights_punctual"],"extensions":{{"KHR_lights_punctual":{{"lights":[{lights}]}}}},
          "nodes":[{nodes}],"scenes":[{{"nodes":[{}]}}]"#,
        nodes_list.join(",")
    );
    std::fs::write(d.join(name), doc.gltf(&rest)).unwrap();
    let file = d.join(name);
    let extra = format!("[[lights]]\ntype = \"gltf\"\nfile = \"{}\"\n", file.display());
    util::try_parse(&util::FLOOR.replace("{extra}", &extra), "floor.toml").map_err(|e| chain(&e))
}

#[test]
fn gltf_punctual_lights_light_the_floor_as_their_photometric_units_say() {
    use std::f64::consts::PI;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let h = std::f32::consts::FRAC_1_SQRT_2;
    // Down: a node turned −90° about x sends its −z to −y.
    let down = format!("\"rotation\":[-{h},0,0,{h}]");
    let check = |scene: &LoadedScene, x: Vec3, truth: f64, what: &str| {
        let r = util::renderer(scene, Backend::Embree);
        let est = util::estimate_at(&r, x, 64, 11);
        let tol = 1e-4 * truth.max(1e-3) + 4.0 * est.std_error();
        assert!((est.mean() - truth).abs() <= tol, "{what} at {x}: {} vs {truth} (tol {tol})", est.mean());
    };
    // A point light of 683 cd (red channel: 1 W/sr) 2 above the floor: E = I/d², L = E/π.
    let s = floor_lit_by(
        d,
        "point.gltf",
        r#"{"type":"point","color":[1,0.5,0.25],"intensity":683}"#,
        r#"{"translation":[0,2,0],"extensions":{"KHR_lights_punctual":{"light":0}}}"#,
    )
    .unwrap();
    check(&s, Vec3::ZERO, 1.0 / 4.0 / PI, "point");
    let x = Vec3::new(1.5, 0.0, 0.0);
    let d2 = 4.0 + 2.25f64;
    check(&s, x, 2.0 / d2.sqrt() / d2 / PI, "point");
    // A directional light of 683·2 lux straight down: E = 2 W/m², L = 2/π.
    let s = floor_lit_by(
        d,
        "sun.gltf",
        r#"{"type":"directional","intensity":1366}"#,
        &format!(r#"{{{down},"extensions":{{"KHR_lights_punctual":{{"light":0}}}}}}"#),
    )
    .unwrap();
    check(&s, Vec3::new(0.3, 0.0, -0.2), 2.0 / PI, "directional");
    // A spot (inner 0.2, outer 0.6 rad) 2 above, pointing down: at angle α from the axis the floor
    // point is (2 tan α, 0, 0), d² = 4/cos²α, cos θ = cos α; the falloff is 1 inside the inner cone,
    // 0 outside the outer, pbrt-v4's smoothstep in cos between.
    let s = floor_lit_by(
        d,
        "spot.gltf",
        r#"{"type":"spot","intensity":683,"spot":{"innerConeAngle":0.2,"outerConeAngle":0.6}}"#,
        &format!(r#"{{"translation":[0,2,0],{down},"extensions":{{"KHR_lights_punctual":{{"light":0}}}}}}"#),
    )
    .unwrap();
    for alpha in [0.1f64, 0.3, 0.4, 0.5, 0.7] {
        let (ci, co, c) = (0.2f64.cos(), 0.6f64.cos(), alpha.cos());
        let f = if c >= ci {
            1.0
        } else if c <= co {
            0.0
        } else {
            let t = (c - co) / (ci - co);
            t * t * (3.0 - 2.0 * t)
        };
        let truth = f * c * c * c / 4.0 / PI;
        check(&s, Vec3::new((2.0 * alpha.tan()) as f32, 0.0, 0.0), truth, &format!("spot, α = {alpha}"));
    }
    // Equal cones (what Blender's exporter writes for a spot of blend 0; the extension asks for
    // inner < outer): a hard edge, full intensity inside 0.5 rad, none outside.
    let s = floor_lit_by(
        d,
        "hard-spot.gltf",
        r#"{"type":"spot","intensity":683,"spot":{"innerConeAngle":0.5,"outerConeAngle":0.5}}"#,
        &format!(r#"{{"translation":[0,2,0],{down},"extensions":{{"KHR_lights_punctual":{{"light":0}}}}}}"#),
    )
    .unwrap();
    for (alpha, inside) in [(0.3f64, true), (0.45, true), (0.55, false), (0.7, false)] {
        let c = alpha.cos();
        let truth = if inside { c * c * c / 4.0 / PI } else { 0.0 };
        check(&s, Vec3::new((2.0 * alpha.tan()) as f32, 0.0, 0.0), truth, &format!("hard spot, α = {alpha}"));
    }
    // Bad cones: one line naming the light.
    let e = floor_lit_by(
        d,
        "bad.gltf",
        r#"{"type":"spot","intensity":1,"spot":{"innerConeAngle":0.7,"outerConeAngle":0.6}}"#,
        r#"{"extensions":{"KHR_lights_punctual":{"light":0}}}"#,
    )
    .map(drop)
    .unwrap_err();
    assert!(
        e.contains("lights[0].file: cannot load") && e.contains("KHR_lights_punctual.lights[0].spot"),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");
}

/// glTF materials through the importer (a `gltf` shape without `material`): each primitive's
/// `pbrMetallicRoughness` is the TOML `pbr` material of the same numbers (same BSDF at every
/// `uv`, and the same image for a quad); textures (one PNG embedded in the GLB's buffer, one an
/// external file) land where glTF puts them — `TEXCOORD_0 (0, 0)` at the image's top-left — with
/// the base colour decoded from sRGB and multiplied by its factor, metallic = B and roughness =
/// G read linear, and the sampler's wrap modes.
#[test]
fn gltf_materials_are_the_toml_pbr_materials() {
    use strata::image_io::{linear_to_srgb, write_image, Image};
    use strata::material::{Bsdf, MetallicRoughness, MIN_ALPHA};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 2×2 images, rows from the top: base colour (linear values, stored as sRGB PNG) and
    // metallic-roughness (G, B as written bytes, read back linear).
    let base_texels = [[0.8f32, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.1, 0.8], [0.5, 0.5, 0.5]];
    let mr_texels = [[0.0f32, 0.3, 0.9], [0.0, 0.6, 0.2], [0.0, 0.9, 0.5], [0.0, 1.0, 1.0]];
    for (name, texels) in [("base.png", &base_texels), ("mr.png", &mr_texels)] {
        let mut image = Image::rgb(2, 2);
        for (i, t) in texels.iter().enumerate() {
            image.pixels[3 * i..3 * i + 3].copy_from_slice(t);
        }
        write_image(&d.join(name), &image).unwrap();
    }
    let base_png = std::fs::read(d.join("base.png")).unwrap();
    // Three quads: material 0 (factors only), material 1 (textured), no material (glTF's
    // default). Texture coordinates at the four texel centres.
    let mut doc = Doc::default();
    let shifted = |dy: f32| QUAD.map(|p| [p[0], p[1] + dy, p[2]]);
    let (p0, p1, p2) = (doc.vec3(&QUAD), doc.vec3(&shifted(1.0)), doc.vec3(&shifted(2.0)));
    let t = doc.vec2(&[[0.25, 0.25], [0.75, 0.25], [0.75, 0.75], [0.25, 0.75]]);
    let i = doc.u16s(&[0, 1, 2, 0, 2, 3]);
    let image_view = doc.accessor(&base_png, base_png.len(), "SCALAR", 5121);
    let vertex_colours = [[1.0f32, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.5, 0.5, 0.5]];
    let c = doc.vec3(&vertex_colours);
    let prim = |p: usize, m: &str| {
        format!(r#"{{"attributes":{{"POSITION":{p},"TEXCOORD_0":{t}}},"indices":{i}{m}}}"#)
    };
    let coloured =
        format!(r#"{{"attributes":{{"POSITION":{p2},"TEXCOORD_0":{t},"COLOR_0":{c}}},"indices":{i}}}"#);
    let rest = |metallic: &str| {
        format!(
            r#""meshes":[{{"primitives":[{},{},{}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0,
            "materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.9,0.5,0.2,1],"metallicFactor":{metallic},"roughnessFactor":0.5}}}},
              {{"pbrMetallicRoughness":{{"baseColorFactor":[1,0.8,0.6,1],"baseColorTexture":{{"index":0}},
                "metallicRoughnessTexture":{{"index":1}},"metallicFactor":1,"roughnessFactor":0.8}}}}],
            "textures":[{{"source":0,"sampler":0}},{{"source":1}}],
            "images":[{{"bufferView":{image_view},"mimeType":"image/png"}},{{"uri":"mr.png"}}],
            "samplers":[{{"wrapS":33071,"wrapT":33648}}]"#,
            prim(p0, r#","material":0"#),
            prim(p1, r#","material":1"#),
            coloured
        )
    };
    std::fs::write(d.join("materials.glb"), doc.glb(&rest("0.25"))).unwrap();
    let toml = r#"
        [materials.plain]
        type = "pbr"
        base_color = [0.9, 0.5, 0.2]
        metallic = 0.25
        roughness = 0.5
        [materials.textured]
        type = "pbr"
        base_color = { texture = "base.png" }
        metallic = 1
        roughness = 0.8
        metallic_roughness = "mr.png"
    "#;
    let text = format!("{SCENE}{toml}[[shapes]]\ntype = \"gltf\"\nfile = \"materials.glb\"\n");
    let s = scene::parse(&text, &d.join("scene.toml"), d).unwrap_or_else(|e| panic!("{}", chain(&e)));
    let w = &s.world;
    // The light's quad, then one object per glTF material.
    assert_eq!(w.object_materials.len(), 4);
    // Named materials in name order: light, m, plain, textured.
    let toml_plain = &w.materials[2];
    let toml_textured = &w.materials[3];
    let (plain, textured, default) = (w.material(1), w.material(2), w.material(3));
    let uvs = w.geometry.meshes.get(2).to_mesh().uvs.as_ref().unwrap().clone();
    for (k, &uv) in uvs.iter().enumerate() {
        assert_eq!(plain.bsdf_at(uv), toml_plain.bsdf_at(uv));
        assert_eq!(default.bsdf_at(uv), Bsdf::MetallicRoughness(MetallicRoughness::new(Vec3::ONE, 1.0, 1.0)));
        // glTF's texture coordinates run from the image's top-left corner: the vertex whose
        // TEXCOORD_0 was (u, v) sees column ⌊2u⌋ of row ⌊2v⌋ from the top (texels stored row by
        // row from the top). The mesh holds Strata's (u, 1 − v).
        let (u_gltf, v_gltf) = (uv.x, 1.0 - uv.y);
        assert!([0.25, 0.75].contains(&u_gltf) && [0.25, 0.75].contains(&v_gltf), "{uv}");
        let texel = 2 * (v_gltf > 0.5) as usize + (u_gltf > 0.5) as usize;
        let Bsdf::MetallicRoughness(g) = textured.bsdf_at(uv) else { panic!() };
        let Bsdf::MetallicRoughness(t) = toml_textured.bsdf_at(uv) else { panic!() };
        let want = Vec3::from(base_texels[texel]) * Vec3::new(1.0, 0.8, 0.6);
        assert!((g.base_color - want).abs().max_element() < 0.01, "vertex {k}: {} vs {want}", g.base_color);
        assert!((g.base_color - t.base_color * Vec3::new(1.0, 0.8, 0.6)).abs().max_element() < 1e-6);
        let [_, rough, metal] = mr_texels[texel].map(|x| (linear_to_srgb(x) * 255.0).round() / 255.0);
        assert!((g.metallic - metal).abs() < 1e-5, "vertex {k}: metallic {} vs {metal}", g.metallic);
        let alpha = ((0.8 * rough) * (0.8 * rough)).max(MIN_ALPHA);
        assert!((g.alpha.x - alpha).abs() < 1e-5, "vertex {k}: alpha {} vs {alpha}", g.alpha.x);
        assert_eq!((g.metallic, g.alpha), (t.metallic, t.alpha));
    }
    // COLOR_0 multiplies the base colour, interpolated: the second triangle (v0, v2, v3) at
    // barycentrics (0.2, 0.3) (no normals, so flat-shaded with vertices of its own).
    let hit = strata::geometry::ray::Hit { t: 1.0, geom_id: 3, prim_id: 1, u: 0.2, v: 0.3 };
    let ray = strata::geometry::ray::Ray::new(Vec3::ZERO, Vec3::Y, 0.5);
    let si = w.geometry.interaction(&ray, &hit);
    let [c0, c2, c3] = [0, 2, 3].map(|k| Vec3::from(vertex_colours[k]));
    let want = c0 * 0.5 + c2 * 0.2 + c3 * 0.3;
    assert!((si.color - want).abs().max_element() < 1e-6, "{} vs {want}", si.color);
    let Bsdf::MetallicRoughness(b) = default.bsdf_at_hit(si.uv, si.color) else { panic!() };
    assert!((b.base_color - want).abs().max_element() < 1e-6);
    // Without glTF materials (a TOML material given) the colours are not read.
    let text = format!("{SCENE}[[shapes]]\nmaterial = \"m\"\ntype = \"gltf\"\nfile = \"materials.glb\"\n");
    let s2 = scene::parse(&text, &d.join("scene.toml"), d).unwrap();
    assert!(s2.world.geometry.meshes.get(1).to_mesh().colors.is_none());
    // Wrap modes: u clamps (u = 0 is the left column alone, not blended with the right one),
    // v mirrors (v = 1.5 in Strata's uv is glTF's v = −0.5, mirrored to 0.5).
    let at = |m: &strata::material::Material, u: f32, v: f32| match m.bsdf_at(glam::Vec2::new(u, v)) {
        Bsdf::MetallicRoughness(b) => b.base_color,
        b => panic!("{b:?}"),
    };
    assert!((at(textured, 0.0, 0.75) - at(textured, 0.25, 0.75)).abs().max_element() < 1e-6, "clamp");
    assert!(
        (at(toml_textured, 0.0, 0.75) - at(toml_textured, 0.25, 0.75)).abs().max_element() > 0.1,
        "repeat"
    );
    assert!((at(textured, 0.6, 1.25) - at(textured, 0.6, 0.75)).abs().max_element() < 1e-6, "mirror");
    assert!(
        (at(textured, 0.6, 1.25) - at(textured, 0.6, 0.25)).abs().max_element() > 0.1,
        "mirror, not repeat"
    );

    // A quad of glTF material 0 renders as the TOML quad of the `pbr` material.
    let (one, rest1) = quad_doc();
    let rest1 = rest1.replace(r#""indices":"#, r#""material":0,"indices":"#)
        + r#","materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.9,0.5,0.2,1],"metallicFactor":0.25,"roughnessFactor":0.5}}]"#;
    std::fs::write(d.join("quad.glb"), one.glb(&rest1)).unwrap();
    let v: Vec<String> = QUAD.iter().map(|p| format!("{p:?}")).collect();
    let quad = format!("[[shapes]]\ntype = \"quad\"\nmaterial = \"plain\"\nvertices = [{}]\n", v.join(", "));
    let toml_quad = scene::parse(&format!("{SCENE}{toml}{quad}"), &d.join("scene.toml"), d).unwrap();
    let gltf_quad = scene::parse(
        &format!("{SCENE}{toml}[[shapes]]\ntype = \"gltf\"\nfile = \"quad.glb\"\n"),
        &d.join("scene.toml"),
        d,
    )
    .unwrap();
    for b in [Backend::Embree, Backend::Bvh] {
        let want = util::render(&toml_quad, b);
        assert!(want.pixels.iter().any(|p| p.mean()[0] > 0.02), "the quad is lit and seen");
        assert!(util::render(&gltf_quad, b) == want, "{b:?}: the glTF material renders differently");
    }

    // Bad factors name the element; a shape other than gltf still needs a material.
    std::fs::write(d.join("bad.glb"), doc.glb(&rest("1.5"))).unwrap();
    let text = format!("{SCENE}[[shapes]]\ntype = \"gltf\"\nfile = \"bad.glb\"\n");
    let e = chain(&scene::parse(&text, &d.join("scene.toml"), d).err().unwrap());
    assert!(e.contains("materials[0].pbrMetallicRoughness.metallicFactor: must be in [0, 1]"), "{e}");
    let text = format!("{SCENE}[[shapes]]\ntype = \"box\"\n");
    let e = chain(&scene::parse(&text, &d.join("scene.toml"), d).err().unwrap());
    assert!(e.contains("shapes[1].material: missing"), "{e}");
}

/// `strata render model.glb`: a glTF file loaded as a whole scene takes its own camera (and
/// that camera's aspect ratio for the film) and its own lights; a file with neither is framed
/// by a camera computed by hand here and lit by a sky and a sun; a damaged one is one line
/// naming the file.
#[test]
fn a_gltf_file_is_a_whole_scene_with_its_own_camera_and_lights_or_a_framing_camera() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (doc, rest) = quad_doc();
    std::fs::write(d.join("bare.glb"), doc.glb(&rest)).unwrap();
    let s = scene::load(&d.join("bare.glb")).unwrap_or_else(|e| panic!("{}", chain(&e)));
    assert_eq!((s.settings.film.width, s.settings.film.height), (512, 512), "the format's default film");
    assert_eq!(s.world.geometry.meshes.iter().map(|m| m.len()).sum::<usize>(), 2, "the quad's two triangles");
    // The quad spans (±1.5, 0, ±1.5): centre 0, bounding radius |(3, 0, 3)|/2. The camera looks at
    // the centre from +z, 15° up, at 1.1·r / sin(20°) (the sphere fills the 40° fov with a 10% margin).
    let r = (18.0f32).sqrt() / 2.0;
    let dist = 1.1 * r / 20f32.to_radians().sin();
    let eye = dist * Vec3::new(0.0, 15f32.to_radians().sin(), 15f32.to_radians().cos());
    let centre = s.world.camera.generate_ray(glam::Vec2::new(256.0, 256.0), glam::Vec2::ZERO, 0.0);
    assert!((centre.o - eye).length() < 1e-4 * dist, "{:?} vs {eye:?}", centre.o);
    assert!(centre.d.normalize().dot(-eye.normalize()) > 1.0 - 1e-6, "{:?}", centre.d);
    let lights = &s.world.lights.lights;
    assert_eq!(lights.len(), 2, "a sky and a sun");
    assert!(matches!(lights[0], strata::light::Light::Environment(_)), "the sky first");
    assert!(matches!(lights[1], strata::light::Light::Distant(_)), "then the sun");
    let image = util::render(&s, Backend::Embree);
    assert!(image.pixels.iter().any(|p| p.mean()[0] > 0.1), "the quad is lit and seen");

    // Its own camera (aspectRatio 2 → a 640×320 film) and its one KHR light, and no sky or sun.
    let rest = r#""meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":2}]}],
          "cameras":[{"type":"perspective","perspective":{"yfov":0.7,"aspectRatio":2.0,"znear":0.1}}],
          "extensionsUsed":["KHR_lights_punctual"],
          "extensions":{"KHR_lights_punctual":{"lights":[{"type":"point","intensity":683}]}},
          "nodes":[{"mesh":0},{"translation":[0,1,6],"camera":0},
                   {"translation":[0,2,0],"extensions":{"KHR_lights_punctual":{"light":0}}}],
          "scenes":[{"nodes":[0,1,2]}]"#;
    std::fs::write(d.join("own.gltf"), doc.gltf(rest)).unwrap();
    let s = scene::load(&d.join("own.gltf")).unwrap_or_else(|e| panic!("{}", chain(&e)));
    assert_eq!((s.settings.film.width, s.settings.film.height), (640, 320));
    let centre = s.world.camera.generate_ray(glam::Vec2::new(320.0, 160.0), glam::Vec2::ZERO, 0.0);
    assert!((centre.o - Vec3::new(0.0, 1.0, 6.0)).length() < 1e-5, "{:?}", centre.o);
    assert!(centre.d.normalize().dot(Vec3::NEG_Z) > 1.0 - 1e-6, "{:?}", centre.d);
    assert_eq!(s.world.lights.lights.len(), 1);
    assert!(matches!(s.world.lights.lights[0], strata::light::Light::Point(_)));

    // Damaged: cut in the middle of its binary chunk.
    let glb = doc.glb(&quad_doc().1);
    std::fs::write(d.join("cut.glb"), &glb[..glb.len() - 20]).unwrap();
    let e = chain(&scene::load(&d.join("cut.glb")).expect_err("a cut file is an error"));
    assert!(e.contains("cut.glb") && !e.contains('\n'), "{e}");
}

/// Sparse accessors (glTF 2.0 §3.6.2.3; Blender's exporter writes shape keys so): a POSITION
/// accessor whose sparse part moves vertex 2 of a quad to (2, 2, 0) is read with the move (and a
/// sparse accessor without a base view is zeros plus its substitutions); sparse parts with
/// indices out of order or past the count, a count of 0 or above the accessor's, and values
/// past their view are one-line errors naming the part.
#[test]
fn sparse_accessors_are_read_and_bad_ones_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let quad = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    // `indices`, `values`: the sparse part; `count`: its count; `base`: whether the accessor
    // has its own view (the quad) or is zeros.
    let write = |name: &str, indices: &[u16], values: &[[f32; 3]], count: usize, base: bool| {
        let mut doc = Doc::default();
        let p = doc.vec3(&quad);
        let i = doc.u16s(&[0, 1, 2, 0, 2, 3]);
        let iv = doc.u16s(indices);
        let vv = doc.vec3(values);
        let mut rest = String::new();
        let sparse = format!(
            r#""sparse":{{"count":{count},"indices":{{"bufferView":{iv},"componentType":5123}},"values":{{"bufferView":{vv}}}}}"#
        );
        let accessor = &mut doc.accessors[p];
        let mut a = accessor.trim_end_matches('}').to_string();
        // The bounds of the substituted quad, as the spec wants them for POSITION.
        a = a.replace(
            r#""min":[0.0, 0.0, 0.0],"max":[1.0, 1.0, 0.0]"#,
            r#""min":[0.0,0.0,0.0],"max":[2.0,2.0,0.0]"#,
        );
        if !base {
            a = a.replace(&format!(r#""bufferView":{p},"#), "");
        }
        *accessor = format!("{a},{sparse}}}");
        write!(
            rest,
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"indices":{i}}}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0"#
        )
        .unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, doc.gltf(&rest)).unwrap();
        path
    };
    let good = write("good.gltf", &[2], &[[2.0, 2.0, 0.0]], 1, true);
    let mesh = scene::gltf::load_gltf(&good).unwrap().mesh;
    let mut want = quad.map(Vec3::from);
    want[2] = Vec3::new(2.0, 2.0, 0.0);
    // The importer may unshare vertices (flat shading): compare the sets of positions.
    let same = |got: &[Vec3], want: &[Vec3]| {
        got.iter().all(|p| want.contains(p)) && want.iter().all(|p| got.contains(p))
    };
    assert!(same(&mesh.positions[0], &want), "the sparse substitution: {:?}", mesh.positions);
    let zeros = write("zeros.gltf", &[1, 2], &[[1.0, 0.0, 0.0], [2.0, 2.0, 0.0]], 2, false);
    let mesh = scene::gltf::load_gltf(&zeros).unwrap().mesh;
    let want = [Vec3::ZERO, Vec3::X, Vec3::new(2.0, 2.0, 0.0)];
    assert!(same(&mesh.positions[0], &want), "zeros base: {:?}", mesh.positions);
    let cases = [
        (write("order.gltf", &[2, 1], &[[2.0, 2.0, 0.0]; 2], 2, true), ".sparse.indices"),
        (write("past.gltf", &[4], &[[2.0, 2.0, 0.0]], 1, true), ".sparse.indices"),
        (write("many.gltf", &[0, 1, 2, 3, 3], &[[2.0, 2.0, 0.0]; 5], 5, true), ".sparse.count"),
        (write("short.gltf", &[1, 2], &[[2.0, 2.0, 0.0]], 2, true), ".sparse.values"),
    ];
    for (path, named) in cases {
        let e = scene::gltf::load_gltf(&path).map(drop).unwrap_err().to_string();
        assert!(
            e.contains("meshes[0].primitives[0].attributes.POSITION (accessors[0])") && e.contains(named),
            "{}: {e}",
            path.display()
        );
        assert!(!e.contains('\n'), "{e}");
    }
}
