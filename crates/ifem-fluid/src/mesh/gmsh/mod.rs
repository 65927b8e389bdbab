//! Import of Gmsh MSH 4.1 files (ASCII and binary) holding linear tetrahedra.
//!
//! What is read:
//! - `$MeshFormat` (version 4.1 only; file type 0 = ASCII or 1 = binary, either endianness),
//! - `$PhysicalNames` (names of physical groups),
//! - `$Entities` (the physical groups of each surface entity),
//! - `$Nodes` (coordinates, taken as micrometres; parametric coordinates are skipped),
//! - `$Elements`: 4-node tetrahedra (Gmsh type 4) become the mesh; triangles and quadrangles
//!   (types 2, 3) on surface entities build the node sets; points and lines are skipped.
//!
//! Other sections (`$Periodic`, `$NodeData`, ...) are skipped. Any other 3D element type
//! (hexahedra, prisms, pyramids, second-order tetrahedra) or a second-order surface element in
//! a physical group is rejected, since the mesh holds a single element kind.
//!
//! Decisions:
//! - **Nodes** are renumbered compactly: only nodes used by a tetrahedron are kept, in
//!   increasing Gmsh tag order (geometry points and nodes of unmeshed entities would otherwise
//!   be dofs without an equation).
//! - **Node sets**: every physical group of surfaces (dimension 2) becomes the node set of its
//!   surface elements' nodes, named by its `$PhysicalNames` entry or `"physical_<tag>"`. A
//!   physical surface with no node on the tetrahedral mesh is an error (a boundary condition on
//!   it would silently do nothing).
//! - **Orientation**: a tetrahedron with negative orientation,
//!   `(x1 − x0)·((x2 − x0)×(x3 − x0)) < 0`, is reoriented by swapping its nodes 1 and 2, and the
//!   number of reoriented tetrahedra is reported on stderr. A degenerate tetrahedron (volume
//!   below 1e-12 of its longest edge cubed) is an error.
//!
//! Every failure, from an unreadable file to a dangling node tag, is
//! [`FluidError::MeshFile`] with the file name and a reason (line or byte position for syntax
//! errors); malformed input never panics.
//!
//! The parser is this module's own: the `mshio` crate (0.4) discards node tags it deems
//! contiguous (assuming file order equals tag order), ignores `$PhysicalNames` and can panic
//! on some malformed headers.
//!
//! Files: `reader` (the byte cursor over ASCII and binary values), `sections` (each MSH section
//! into the file's contents, still in Gmsh tags), `convert` (those contents into the tet4 mesh:
//! numbering, orientation, node sets), `tests`.

mod convert;
mod reader;
mod sections;
#[cfg(test)]
mod tests;

use std::path::Path;

use super::Mesh;
use crate::FluidError;
use sections::RawFile;

/// Reads a Gmsh MSH 4.1 file (ASCII or binary) of 4-node tetrahedra into a tet4 [`Mesh`]
/// (coordinates in µm as written in the file). See the module documentation for node
/// numbering, node sets and orientation.
///
/// Errors: [`FluidError::MeshFile`] naming `path` when the file cannot be read or is not a
/// valid MSH 4.1 tetrahedral mesh.
pub fn read_gmsh_msh41(path: &Path) -> Result<Mesh, FluidError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| FluidError::MeshFile {
        path: name.clone(),
        reason: format!("cannot read the file: {e}"),
    })?;
    parse_gmsh_msh41(&bytes, &name)
}

/// Parses the bytes of a Gmsh MSH 4.1 file (ASCII or binary) into a tet4 [`Mesh`]
/// (coordinates in µm); `name` labels the source in errors.
///
/// Errors: [`FluidError::MeshFile`] with `path = name` for malformed input, a file without
/// tetrahedra, or unsupported element types.
pub fn parse_gmsh_msh41(bytes: &[u8], name: &str) -> Result<Mesh, FluidError> {
    let file_err = |reason: String| FluidError::MeshFile { path: name.to_string(), reason };
    let raw = RawFile::parse(bytes).map_err(file_err)?;
    let (mesh, reoriented) = raw.into_mesh().map_err(file_err)?;
    if reoriented > 0 {
        eprintln!(
            "ifem-fluid: {name}: reoriented {reoriented} of {} tetrahedra with negative orientation",
            mesh.n_elements()
        );
    }
    Ok(mesh)
}

/// A parsing step's result; the error is the reason, without the file name.
type Parse<T> = Result<T, String>;
