//! # finepose
//!
//! Fine pose estimation of objects with exact 3D models, after "Parsing IKEA Objects: Fine Pose
//! Estimation" (Lim, Pirsiavash, Torralba, ICCV 2013), in Rust for WebAssembly and native.
//!
//! The pipeline, one module per stage, each using only the stages above it in this list
//! (ARCHITECTURE.md; `scripts/layers.sh` checks it):
//! 1. [`geometry`]: the camera and pose contract, PnP, Levenberg–Marquardt, the Eq. 9 pose error.
//! 2. [`image`]: decode the photograph (with limits), edge maps and the features every term reads;
//!    [`model`]: load the glTF model into a validated [`Mesh`], its edges, the IKEA-size catalog;
//!    [`detection`]: the output types.
//! 3. [`render`]: a CPU rasterizer (depth, mask, face ids, normals, edge maps, outlines).
//! 4. [`detect`]: the interest-point detectors; [`search`]: candidate poses by RANSAC;
//!    [`score`]: global alignment G(P) (Eqs. 5–8), the linear SVM (Eq. 1), non-maximum suppression
//!    and the fine refinement; [`session`]: all of it, run in bounded slices.
//! 5. [`eval`], beside the pipeline (which never uses it): pose and box AP, the JSON contracts,
//!    synthetic ground truth.
//! 6. The faces: [`label`], the labelling tool of the page (the paper's Fig. 4): picking model
//!    points, fitting the pose to clicked pairs, the labelled ground truth; [`preview`]; the wasm API;
//!    [`bench`], the fixed inputs and units of work the native and wasm benchmarks share.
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
pub mod work;

#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use error::Error;
pub use geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};
pub use model::mesh::{Aabb, Mesh, MeshError};
