//! PLY meshes (ASCII, binary little and big endian; read through `ply-rs-bw`): the `vertex`
//! element's `x y z`, `nx ny nz` and `u v` (or `s t`, `texture_u texture_v`, `texture_s
//! texture_t`) when the header declares them, and the `face` element's `vertex_indices` (or
//! `vertex_index`) lists, fan-triangulated. Other elements and properties are read past.

use std::path::Path;

use glam::{Vec2, Vec3};
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{ElementDef, Property, PropertyAccess, PropertyAccessResult};
use thiserror::Error;

use crate::geometry::TriangleMesh;

/// Why a PLY file gives no mesh.
#[derive(Debug, Error)]
pub enum PlyError {
    /// The file cannot be read: missing, not a regular file, or over the size bound.
    #[error(transparent)]
    Open(std::io::Error),
    /// `ply-rs-bw` cannot parse the header or the payload (the message is its own, with the
    /// line for ASCII files).
    #[error("not a valid PLY file: {0}")]
    Parse(String),
    #[error("the file has no `vertex` element with `x`, `y` and `z` properties")]
    NoVertices,
    #[error("the file has no faces (a `face` element with a `vertex_indices` list)")]
    NoFaces,
    /// A face (0-based, as PLY elements are counted) with fewer than 3 vertices, or an index
    /// that is negative or past the last vertex.
    #[error("face {face}: {message}")]
    BadFace { face: usize, message: String },
    /// A vertex (0-based) with a NaN or infinite coordinate, normal or uv.
    #[error("vertex {vertex} is not finite")]
    NotFinite { vertex: usize },
}

/// The vertex properties read, by slot: position, normal, uv.
const SLOTS: [&[&str]; 8] = [
    &["x"],
    &["y"],
    &["z"],
    &["nx"],
    &["ny"],
    &["nz"],
    &["u", "s", "texture_u", "texture_s"],
    &["v", "t", "texture_v", "texture_t"],
];

fn slot(name: &str) -> Option<usize> {
    SLOTS.iter().position(|names| names.contains(&name))
}

/// One `vertex` element: the slots of [`SLOTS`].
struct PlyVertex([f32; 8]);

impl PropertyAccess for PlyVertex {
    fn new() -> Self {
        PlyVertex([0.0; 8])
    }
    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        match (slot(name), property.to_f32_lossy()) {
            (Some(i), Some(v)) => {
                self.0[i] = v;
                PropertyAccessResult::Set
            }
            _ => PropertyAccessResult::Ignored,
        }
    }
}

/// One `face` element: its vertex indices (`None` when the list held a negative index).
struct PlyFace(Option<Vec<u32>>);

impl PropertyAccess for PlyFace {
    fn new() -> Self {
        PlyFace(Some(Vec::new()))
    }
    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        if name == "vertex_indices" || name == "vertex_index" {
            self.0 = property.to_u32_list();
            PropertyAccessResult::Set
        } else {
            PropertyAccessResult::Ignored
        }
    }
}

/// Any other element: read past.
struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Self {
        Skip
    }
}

/// Whether element `e` declares every property of slots `range`.
fn declares(e: &ElementDef, range: std::ops::Range<usize>) -> bool {
    range.into_iter().all(|i| e.properties.keys().any(|k| SLOTS[i].contains(&k.as_str())))
}

/// Loads the PLY file at `path` into one mesh (positions; normals and uvs when the header
/// declares them; every polygon fan-triangulated: `(v0, vi, vi+1)`).
pub fn load_ply(path: &Path) -> Result<TriangleMesh, PlyError> {
    let bytes = crate::fsutil::read_input(path, crate::fsutil::MAX_MESH_BYTES).map_err(PlyError::Open)?;
    let parse = |e: ply_rs_bw::parser::ParseError| {
        // Its message, on one line (it holds newlines and tabs).
        PlyError::Parse(e.to_string().split_whitespace().collect::<Vec<_>>().join(" "))
    };
    let mut reader = Reader::new(&bytes[..]);
    let header = Parser::<Skip>::new().read_header(&mut reader).map_err(parse)?;
    let mut vertices: Option<Vec<PlyVertex>> = None;
    let mut faces: Vec<PlyFace> = Vec::new();
    let (mut has_normals, mut has_uvs) = (false, false);
    for element in header.elements.values() {
        match element.name.as_str() {
            "vertex" if vertices.is_none() => {
                if !declares(element, 0..3) {
                    return Err(PlyError::NoVertices);
                }
                has_normals = declares(element, 3..6);
                has_uvs = declares(element, 6..8);
                let v = Parser::<PlyVertex>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(parse)?;
                vertices = Some(v);
            }
            "face" if faces.is_empty() => {
                faces = Parser::<PlyFace>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(parse)?;
            }
            _ => {
                Parser::<Skip>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(parse)?;
            }
        }
    }
    let vertices = vertices.ok_or(PlyError::NoVertices)?;
    if let Some(bad) = vertices.iter().position(|v| v.0.iter().any(|c| !c.is_finite())) {
        return Err(PlyError::NotFinite { vertex: bad });
    }
    let n = vertices.len();
    let mut indices = Vec::new();
    for (f, face) in faces.iter().enumerate() {
        let bad = |message: String| PlyError::BadFace { face: f, message };
        let Some(list) = &face.0 else {
            return Err(bad("a vertex index is negative".into()));
        };
        if list.len() < 3 {
            return Err(bad(format!("{} vertices (a face needs at least 3)", list.len())));
        }
        if let Some(&i) = list.iter().find(|&&i| i as usize >= n) {
            return Err(bad(format!("vertex index {i} is past the last vertex ({})", n.saturating_sub(1))));
        }
        indices.extend(list[1..].windows(2).map(|w| [list[0], w[0], w[1]]));
    }
    if indices.is_empty() {
        return Err(PlyError::NoFaces);
    }
    let mut mesh =
        TriangleMesh::new(vertices.iter().map(|v| Vec3::new(v.0[0], v.0[1], v.0[2])).collect(), indices);
    if has_normals {
        mesh.normals = Some(vec![vertices.iter().map(|v| Vec3::new(v.0[3], v.0[4], v.0[5])).collect()]);
    }
    if has_uvs {
        mesh.uvs = Some(vertices.iter().map(|v| Vec2::new(v.0[6], v.0[7])).collect());
    }
    Ok(mesh)
}
