//! OBJ meshes (read through `tobj`), and a deforming mesh's time steps from one file each (OBJ
//! or PLY, [`super::ply`]).

use std::path::Path;

use glam::{Vec2, Vec3};
use thiserror::Error;

use super::{Builder, SceneError};
use crate::geometry::TriangleMesh;

/// Why an OBJ file gives no mesh.
#[derive(Debug, Error)]
pub enum ObjError {
    /// The file cannot be read: missing, not a regular file, or over the size bound.
    #[error(transparent)]
    Open(std::io::Error),
    /// `tobj` cannot parse it.
    #[error(transparent)]
    Read(#[from] tobj::LoadError),
    #[error("the file has no faces")]
    NoFaces,
    /// A vertex (1-based, as OBJ counts) with a NaN or infinite coordinate.
    #[error("vertex {vertex} is not finite")]
    NotFinite { vertex: usize },
}

/// Loads every model of an OBJ file into one mesh (positions, and normals and uvs when every
/// model has them).
pub fn load_obj(path: &Path) -> Result<TriangleMesh, ObjError> {
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    // Bounded, regular-file read (`fsutil`); `mtllib` files are not read (materials come from the scene).
    let bytes = crate::fsutil::read_input(path, crate::fsutil::MAX_MESH_BYTES).map_err(ObjError::Open)?;
    let no_mtl = |_: &Path| Err(tobj::LoadError::OpenFileFailed);
    let (models, _materials) = tobj::load_obj_buf(&mut &bytes[..], &options, no_mtl)?;
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mut indices = Vec::new();
    let all_normals = models.iter().all(|m| !m.mesh.normals.is_empty());
    let all_uvs = models.iter().all(|m| !m.mesh.texcoords.is_empty());
    for model in &models {
        let m = &model.mesh;
        let base = positions.len() as u32;
        positions.extend(m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        if all_normals {
            normals.extend(m.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])));
        }
        if all_uvs {
            uvs.extend(m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], t[1])));
        }
        indices.extend(m.indices.chunks_exact(3).map(|t| [base + t[0], base + t[1], base + t[2]]));
    }
    if indices.is_empty() {
        return Err(ObjError::NoFaces);
    }
    if let Some(bad) = positions.iter().position(|p| !p.is_finite()) {
        return Err(ObjError::NotFinite { vertex: bad + 1 });
    }
    let mut mesh = TriangleMesh::new(positions, indices);
    if all_normals && normals.len() == mesh.positions[0].len() {
        mesh.normals = Some(vec![normals]);
    }
    if all_uvs && uvs.len() == mesh.positions[0].len() {
        mesh.uvs = Some(uvs);
    }
    Ok(mesh)
}

/// Why a mesh file (of any format) gives no mesh.
#[derive(Debug, Error)]
pub enum MeshError {
    #[error(transparent)]
    Obj(#[from] ObjError),
    #[error(transparent)]
    Ply(#[from] super::ply::PlyError),
    #[error(transparent)]
    Gltf(#[from] super::gltf::GltfError),
}

impl Builder<'_> {
    /// One mesh from `files` (each `(key, name)`, relative to the scene): the first file's,
    /// with every further file a time step of its vertices (and normals, when all have them).
    /// `load` reads one file (OBJ or PLY).
    pub(super) fn mesh_steps<E: Into<MeshError>>(
        &self,
        files: &[(String, &String)],
        load: fn(&Path) -> Result<TriangleMesh, E>,
    ) -> Result<TriangleMesh, SceneError> {
        let mut steps = Vec::new();
        for (key, f) in files {
            let file = self.base.join(f);
            self.loaded.borrow_mut().push(file.clone());
            let m = load(&file).map_err(|source| SceneError::Mesh {
                path: self.path.into(),
                key: key.clone(),
                file: file.clone(),
                source: source.into(),
            })?;
            steps.push(m);
        }
        let mut first = steps.remove(0);
        for ((key, _), m) in files[1..].iter().zip(steps) {
            if m.indices != first.indices {
                return Err(
                    self.invalid(key, "every time step must have the same vertices and faces as the first")
                );
            }
            first.positions.push(m.positions.into_iter().next().unwrap_or_default());
            if let (Some(n), Some(mn)) = (&mut first.normals, m.normals) {
                n.extend(mn);
            }
        }
        if first.normals.as_ref().is_some_and(|n| n.len() != first.positions.len()) {
            first.normals = None;
        }
        Ok(first)
    }
}
