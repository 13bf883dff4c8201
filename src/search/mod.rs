//! Pose search (docs/METHOD.md, "Search and learning", Algorithm 1): candidate poses from scored 2D↔3D
//! correspondences by RANSAC, each polished by Levenberg–Marquardt on D (Eq. 4).
//!
//! - [`ransac`]: the resumable candidate generator ([`ransac::Search`]).
//! - [`pose_distance`]: the Eq. 9 error used to drop duplicate candidates.

pub mod ransac;

pub use ransac::{
    Candidate, Correspondence, FocalMode, Search, SearchCamera, SearchConfig, SearchError,
};

use crate::geometry::camera::ModelToCamera;
use crate::geometry::pose_error::pose_error;
use crate::geometry::{Point3, Real};

/// Eq. 9: `Σᵢ ‖E_b Xᵢ − E_a Xᵢ‖ / Σᵢ ‖E_a Xᵢ‖` over the model points (camera space), with `a` the
/// reference. 0 for identical poses; `Real::INFINITY` when there are no points or a zero denominator.
/// [`crate::geometry::pose_error::pose_error`] (also the evaluator's), with the arguments in search
/// order.
pub(crate) fn pose_distance(vertices: &[Point3], a: &ModelToCamera, b: &ModelToCamera) -> Real {
    pose_error(vertices, b, a)
}
