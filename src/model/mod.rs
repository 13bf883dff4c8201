//! Models: the validated [`Mesh`], glTF 2.0 loading and writing (the only glTF-aware module), the
//! IKEA-size catalog and the shapes it is built from, the mesh's edges ([`MeshEdges`]), 3D interest
//! points and lines.

pub mod catalog;
pub mod edges;
pub mod gltf;
pub mod interest;
pub mod mesh;
pub mod shapes;
pub mod shells;
pub mod simplify;

pub use edges::{MeshEdge, MeshEdges};
pub use mesh::{Aabb, Mesh, MeshError};
