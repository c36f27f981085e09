//! Triangle meshes from Wavefront OBJ and MTL files: our own readers, so that every error names
//! the file, line and column, and so that valid MTL files that crash other loaders load.

mod error;
mod material;
pub mod mtl;
pub mod obj;

pub use error::MeshError;
pub use material::{mtl_material, MtlShading};
