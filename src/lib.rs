//! # finepose
//!
//! Fine pose estimation of objects with exact 3D models, after "Parsing IKEA Objects: Fine Pose
//! Estimation" (Lim, Pirsiavash, Torralba, ICCV 2013), in Rust for WebAssembly and native.
//!
//! The pipeline, one module per stage:
//! 1. [`image`]: decode the photograph (with limits), edge maps and the features every term reads.
//! 2. [`model`]: load the glTF model into a validated [`Mesh`]; the IKEA-size catalog.
//! 3. [`render`]: a CPU rasterizer (depth, mask, face ids, normals, edge maps, outlines).
//! 4. detectors and candidates build on these; [`score`]: global alignment G(P) (Eqs. 5–8), the
//!    linear SVM (Eq. 1), non-maximum suppression and the fine refinement.
//! 5. [`eval`]: the Eq. 9 error, pose and box AP, synthetic ground truth.
//! 6. [`label`]: the labelling tool of the page (the paper's Fig. 4): picking model points, fitting the
//!    pose to clicked pairs, the labelled ground truth.
//!
//! [`bench`] holds the fixed inputs and units of work the native and wasm benchmarks share.
//!
//! The camera and pose contract (`X_cam = R·X_model + t`, OpenCV axes, principal point at the
//! image centre, pixel centres at k + 0.5) is stated once, in [`geometry::camera`].
//!
//! The core never reads a clock and never uses a global RNG: seeds ([`rng::Pcg32`]) and work
//! budgets come in from the caller, so the same seed gives the same answer natively and in wasm.

pub mod bench;
pub mod detect;
pub mod detection;
pub mod error;
pub mod eval;
pub mod geometry;
pub mod image;
pub mod label;
pub mod model;
pub mod preview;
pub mod render;
pub mod rng;
pub mod score;
pub mod search;
pub mod session;

#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use error::Error;
pub use geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};
pub use model::mesh::{Aabb, Mesh, MeshError};
