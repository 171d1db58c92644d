//! Mesh import from OBJ (through `tobj`); the tessellated shapes live in
//! [`crate::geometry::shapes`] and are re-exported here for the loader.

use std::path::Path;

use glam::{Vec2, Vec3};

pub use crate::geometry::shapes::{disk, quad, sphere, tube, unit_box};
use crate::geometry::TriangleMesh;

/// Loads every model of an OBJ file into one mesh (positions, and normals and uvs when every
/// model has them).
pub fn load_obj(path: &Path) -> Result<TriangleMesh, String> {
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, _materials) = tobj::load_obj(path, &options).map_err(|e| e.to_string())?;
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
        return Err("the file has no faces".into());
    }
    if let Some(bad) = positions.iter().position(|p| !p.is_finite()) {
        return Err(format!("vertex {} is not finite", bad + 1));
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
