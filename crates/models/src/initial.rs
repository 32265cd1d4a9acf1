//! Initial data read from files: nodal fields of a `.vtu` on the model's mesh.

use std::path::Path;

use motile_mesh::QuadMesh;

use crate::error::ModelError;

/// Reads the scalar point fields `names` from the `.vtu` (or `.msh`) at `path` and maps them to
/// the vertices of `mesh`, matching nodes by position within `tolerance`.
///
/// # Errors
/// [`ModelError::InitialData`] if the file cannot be read, lacks a field, has a NaN or infinite
/// value in one (naming the field, the value's index in the file and the line), has a
/// different number of nodes, or a node of `mesh` has no node of the file within `tolerance`.
pub fn read_nodal_fields(
    path: &Path,
    mesh: &QuadMesh,
    names: &[&str],
    tolerance: f64,
) -> Result<Vec<Vec<f64>>, ModelError> {
    let bad = |reason: String| ModelError::InitialData { reason };
    // The reader's errors name the file already.
    let read = motile_mesh::io::read_mesh(path).map_err(|e| bad(crate::error::chain(&e)))?;
    let file_points = read.mesh.vertices();
    if file_points.len() != mesh.num_vertices() {
        return Err(bad(format!(
            "{} has {} nodes, the mesh has {}",
            path.display(),
            file_points.len(),
            mesh.num_vertices()
        )));
    }
    let map = mesh
        .match_vertices(file_points, tolerance)
        .map_err(|e| bad(format!("{}: {}", path.display(), crate::error::chain(&e))))?;
    let mut out = Vec::with_capacity(names.len());
    for name in names {
        let values = read
            .require_finite_point_scalar(name)
            .map_err(|e| bad(format!("{}: {}", path.display(), crate::error::chain(&e))))?;
        // map[i] = index in the file of mesh vertex i.
        out.push(map.iter().map(|&j| values[j]).collect());
    }
    Ok(out)
}
