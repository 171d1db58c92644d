//! PLY import (`type = "ply"`): one mesh written by the test as OBJ and as PLY in ASCII, binary
//! little endian and binary big endian (with other scalar types, an extra property and an
//! extra element to read past) loads as the same triangles — corner by corner, positions,
//! normals and uvs bit for bit — and renders the identical image on both backends; damaged
//! files give one line naming the scene key, the file and the face or vertex.

use std::fmt::Write as _;
use std::path::Path;

use glam::{Vec2, Vec3};
use strata::accel::Backend;
use strata::geometry::TriangleMesh;
use strata::scene::{self, LoadedScene};

use crate::util;

/// The test mesh: a cube `[-1, 1]³` (24 vertices: a normal and uvs per face corner, six
/// quads) and a pentagonal lid above it (5 vertices, one polygon): fan triangulation of quads
/// and of a pentagon, normals and uvs on every vertex.
struct Polys {
    p: Vec<Vec3>,
    n: Vec<Vec3>,
    uv: Vec<Vec2>,
    faces: Vec<Vec<u32>>,
}

fn polys() -> Polys {
    let mut m = Polys { p: Vec::new(), n: Vec::new(), uv: Vec::new(), faces: Vec::new() };
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            let (u, v) = (Vec3::new(n.y, n.z, n.x), Vec3::new(n.z, n.x, n.y));
            let base = m.p.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                m.p.push(n + u * a + v * b * sign);
                m.n.push(n);
                m.uv.push(Vec2::new(0.5 + 0.5 * a, 0.3 + 0.25 * b));
            }
            m.faces.push((base..base + 4).collect());
        }
    }
    let base = m.p.len() as u32;
    for k in 0..5 {
        let a = k as f32 * std::f32::consts::TAU / 5.0;
        m.p.push(Vec3::new(0.9 * a.cos(), 1.6, -0.9 * a.sin()));
        m.n.push(Vec3::new(0.1 * a.cos(), 1.0, 0.0).normalize());
        m.uv.push(Vec2::new(0.5 + 0.4 * a.cos(), 0.5 + 0.4 * a.sin()));
    }
    m.faces.push((base..base + 5).collect());
    m
}

fn obj_text(m: &Polys) -> String {
    let mut s = String::new();
    for p in &m.p {
        writeln!(s, "v {} {} {}", p.x, p.y, p.z).unwrap();
    }
    for n in &m.n {
        writeln!(s, "vn {} {} {}", n.x, n.y, n.z).unwrap();
    }
    for t in &m.uv {
        writeln!(s, "vt {} {}", t.x, t.y).unwrap();
    }
    for f in &m.faces {
        s += "f";
        for i in f {
            write!(s, " {0}/{0}/{0}", i + 1).unwrap();
        }
        s += "\n";
    }
    s
}

fn ply_ascii(m: &Polys) -> Vec<u8> {
    let mut s = format!(
        "ply\nformat ascii 1.0\ncomment written by tests/ply.rs\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n\
         property float nz\nproperty float u\nproperty float v\nelement face {}\n\
         property list uchar int vertex_indices\nend_header\n",
        m.p.len(),
        m.faces.len()
    );
    for i in 0..m.p.len() {
        let (p, n, t) = (m.p[i], m.n[i], m.uv[i]);
        writeln!(s, "{} {} {} {} {} {} {} {}", p.x, p.y, p.z, n.x, n.y, n.z, t.x, t.y).unwrap();
    }
    for f in &m.faces {
        write!(s, "{}", f.len()).unwrap();
        for i in f {
            write!(s, " {i}").unwrap();
        }
        s += "\n";
    }
    s.into_bytes()
}

/// Binary PLY: little endian with `float` and `s t` uvs, an extra `uchar red` per vertex and
/// an `edge` element after the faces; big endian with `double` positions, `float32` normals,
/// `texture_u texture_v`, `uint8 uint32` index lists and an `edge` element before the faces.
fn ply_binary(m: &Polys, big: bool) -> Vec<u8> {
    let f32b = |x: f32| if big { x.to_be_bytes() } else { x.to_le_bytes() };
    let f64b = |x: f64| if big { x.to_be_bytes() } else { x.to_le_bytes() };
    let u32b = |x: u32| if big { x.to_be_bytes() } else { x.to_le_bytes() };
    let (vertex_props, uv, list, edge_before) = if big {
        (
            "property double x\nproperty double y\nproperty double z\nproperty float32 nx\n\
             property float32 ny\nproperty float32 nz\n",
            ("texture_u", "texture_v"),
            "uint8 uint32",
            true,
        )
    } else {
        (
            "property float x\nproperty float y\nproperty float z\nproperty uchar red\n\
             property float nx\nproperty float ny\nproperty float nz\n",
            ("s", "t"),
            "uchar int",
            false,
        )
    };
    let edge_header = "element edge 2\nproperty int vertex1\nproperty int vertex2\n";
    let mut header = format!(
        "ply\nformat binary_{}_endian 1.0\nelement vertex {}\n{vertex_props}property float {}\nproperty float {}\n",
        if big { "big" } else { "little" },
        m.p.len(),
        uv.0,
        uv.1
    );
    if edge_before {
        header += edge_header;
    }
    write!(header, "element face {}\nproperty list {list} vertex_indices\n", m.faces.len()).unwrap();
    if !edge_before {
        header += edge_header;
    }
    header += "end_header\n";
    let mut b = header.into_bytes();
    for i in 0..m.p.len() {
        let (p, n, t) = (m.p[i], m.n[i], m.uv[i]);
        for c in p.to_array() {
            if big {
                b.extend(f64b(c as f64));
            } else {
                b.extend(f32b(c));
            }
        }
        if !big {
            b.push(200);
        }
        for c in n.to_array().into_iter().chain(t.to_array()) {
            b.extend(f32b(c));
        }
    }
    let mut edges = Vec::new();
    for (a, c) in [(0u32, 1u32), (1, 2)] {
        edges.extend(u32b(a));
        edges.extend(u32b(c));
    }
    if edge_before {
        b.extend(&edges);
    }
    for f in &m.faces {
        b.push(f.len() as u8);
        for &i in f {
            b.extend(u32b(i));
        }
    }
    if !edge_before {
        b.extend(&edges);
    }
    b
}

/// Every triangle's corners (position, normal, uv), in order.
fn corners(m: &TriangleMesh) -> Vec<[(Vec3, Vec3, Vec2); 3]> {
    let (n, uv) = (&m.normals.as_ref().expect("normals")[0], m.uvs.as_ref().expect("uvs"));
    m.indices.iter().map(|t| t.map(|i| (m.positions[0][i as usize], n[i as usize], uv[i as usize]))).collect()
}

const SCENE: &str = r#"
[camera]
from = [3.5, 4.2, 5.0]
to = [0, 0.3, 0]
fov = 40
[film]
resolution = [40, 32]
spp = 4
[render]
max_depth = 3
[materials.m]
albedo = { checker = { a = [0.8, 0.2, 0.1], b = [0.1, 0.6, 0.8], scale = 6 } }
[materials.light]
albedo = 0
emission = [4, 4, 4]
[[shapes]]
type = "quad"
material = "light"
vertices = [[-2, 5, -2], [-2, 5, 2], [2, 5, 2], [2, 5, -2]]
[[shapes]]
type = "{type}"
material = "m"
file = "{file}"
"#;

fn scene_for(dir: &Path, ty: &str, file: &str) -> Result<LoadedScene, scene::SceneError> {
    let text = SCENE.replace("{type}", ty).replace("{file}", file);
    scene::parse(&text, &dir.join("scene.toml"), dir)
}

#[test]
fn ply_in_ascii_and_both_binary_orders_is_the_obj_mesh_and_renders_identically() {
    let m = polys();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("mesh.obj"), obj_text(&m)).unwrap();
    std::fs::write(d.join("ascii.ply"), ply_ascii(&m)).unwrap();
    std::fs::write(d.join("le.ply"), ply_binary(&m, false)).unwrap();
    std::fs::write(d.join("be.ply"), ply_binary(&m, true)).unwrap();

    let obj = scene_for(d, "obj", "mesh.obj").unwrap();
    let obj_mesh = &obj.world.geometry.meshes.get(1).to_mesh();
    // 6 quads → 12 triangles, the pentagon → 3.
    assert_eq!(obj_mesh.len(), 15);
    let want = corners(obj_mesh);
    // The PLY's own fan (v0, vi, vi+1) of each polygon, from the polygons themselves.
    let fan: Vec<[u32; 3]> = m
        .faces
        .iter()
        .flat_map(|f| f[1..].windows(2).map(|w| [f[0], w[0], w[1]]).collect::<Vec<_>>())
        .collect();
    let own: Vec<_> =
        fan.iter().map(|t| t.map(|i| (m.p[i as usize], m.n[i as usize], m.uv[i as usize]))).collect();
    assert_eq!(want, own, "tobj's triangulation is the same fan");
    let images: Vec<_> = [Backend::Embree, Backend::Bvh].into_iter().map(|b| util::render(&obj, b)).collect();
    for file in ["ascii.ply", "le.ply", "be.ply"] {
        let ply = scene_for(d, "ply", file).unwrap_or_else(|e| panic!("{file}: {e}: {:?}", e.source()));
        let mesh = &ply.world.geometry.meshes.get(1).to_mesh();
        assert_eq!(mesh.positions[0].len(), m.p.len(), "{file}: the PLY's own vertices");
        assert_eq!(corners(mesh), want, "{file}");
        for (b, image) in [Backend::Embree, Backend::Bvh].into_iter().zip(&images) {
            assert!(util::render(&ply, b) == *image, "{file} on {b:?}: not the OBJ's image");
        }
    }
}

use std::error::Error as _;

/// The whole error chain on one line, as the command line prints it.
fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(c) = src {
        write!(s, ": {c}").unwrap();
        src = c.source();
    }
    s
}

#[test]
fn damaged_ply_files_give_one_line_naming_the_file_and_the_face() {
    let m = polys();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ascii = String::from_utf8(ply_ascii(&m)).unwrap();
    let le = ply_binary(&m, false);
    let mut nan = polys();
    nan.p[1].y = f32::NAN;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated.ply", le[..le.len() - 30].to_vec(), "not a valid PLY file"),
        ("nan.ply", ply_binary(&nan, false), "vertex 1 is not finite"),
        (
            "past.ply",
            ascii.replace("\n4 4 5 6 7\n", "\n4 4 5 6 70\n").into_bytes(),
            "face 1: vertex index 70",
        ),
        (
            "negative.ply",
            ascii.replace("\n4 4 5 6 7\n", "\n4 4 5 -6 7\n").into_bytes(),
            "face 1: a vertex index is negative",
        ),
        ("two.ply", ascii.replace("\n4 4 5 6 7\n", "\n2 4 5\n").into_bytes(), "face 1: 2 vertices"),
        ("noface.ply", ascii.replace("element face 7", "element face 0").into_bytes(), "no faces"),
        ("obj.ply", obj_text(&m).into_bytes(), "not a valid PLY file"),
    ];
    for (file, bytes, want) in cases {
        std::fs::write(d.join(file), &bytes).unwrap();
        let e = scene_for(d, "ply", file).map(drop).expect_err(file);
        let line = chain(&e);
        assert!(!line.contains('\n'), "{line}");
        assert!(line.contains(&format!("shapes[1].file: cannot load {}", d.join(file).display())), "{line}");
        assert!(line.contains(want), "{file}: {line}");
    }
    let e = scene_for(d, "ply", "gone.ply").map(drop).unwrap_err();
    assert!(chain(&e).contains("gone.ply: No such file"), "{}", chain(&e));
}
