//! Scoring candidates by global alignment (docs/METHOD.md, "G: global alignment", Eqs. 5–8, and "Search
//! and learning", steps 4–5): the features of a render at a candidate pose against the photograph,
//! a linear SVM over them (Eq. 1, higher is better), non-maximum suppression, and the local
//! refinement that turns a near pose into a fine one.
//!
//! - [`image_side`]: what is computed once per photograph ([`PhotoFeatures`]).
//! - [`features`]: G(P) for one candidate ([`GlobalScorer`], [`FEATURE_NAMES`] documents every entry).
//! - [`svm`]: the linear SVM (dual coordinate descent), weights shipped in `data/svm.json`.
//! - [`nms`]: greedy non-maximum suppression by pose distance and box overlap.
//! - [`refine`]: edge-based Gauss–Newton refinement of a pose (6 or 7 parameters).

pub mod confidence;
pub mod contrast;
pub mod features;
pub mod image_side;
pub mod nms;
pub mod refine;
pub mod svm;

pub use confidence::Calibration;
pub use features::{FEATURE_DIM, FEATURE_NAMES, GlobalScorer, Proposal};
pub use image_side::{PhotoFeatures, PhotoParams};
pub use nms::{NmsOptions, non_maximum_suppression};
pub use refine::{RefineOptions, RefineOutcome, Termination, refine_and_keep_better, refine_pose};
pub use svm::{LinearSvm, SvmParams};

use crate::image::gray::FeatureError;

/// The options of every render the scoring makes of a pose (its chamfers, HOGs, coverages,
/// contrast and refinement): over the candidate's window `roi`, without the back faces of closed
/// shells ([`crate::render::RenderOptions::cull_back_faces`]; the renderer stands down where
/// that is not exact: a camera inside the model's box, a vertex behind the near plane, a mirrored
/// pose). It halves the overdraw of boxes inside boxes (MICKE) and took 0.92× of the time per
/// image, with correct tops within noise on both domains over four RANSAC seeds (own 224 → 222 of
/// 288, path-traced 80 → 84 of 120; docs/history/PERFORMANCE-log.md, sessions 21 and 23).
pub(crate) fn window_render(roi: [u32; 4]) -> crate::render::RenderOptions {
    crate::render::RenderOptions::default()
        .roi(roi)
        .cull_back_faces(true)
}

/// What scoring can fail on. Each message is a sentence a person understands.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScoreError {
    /// An image feature could not be computed.
    #[error(transparent)]
    Feature(#[from] FeatureError),
    /// A feature vector has the wrong length for the weights.
    #[error("the feature vector has {got} entries but the SVM weights expect {expected}")]
    Dimension {
        /// Entries the weights expect.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// The SVM weights file could not be read.
    #[error("the SVM weights could not be read: {0}")]
    BadWeights(String),
    /// Training data was unusable.
    #[error("cannot train the SVM: {0}")]
    BadTraining(String),
    /// Parts that must agree (image sizes, lengths) do not.
    #[error("inconsistent inputs: {0}")]
    Inconsistent(String),
    /// The candidate's focal length is not a positive finite number.
    #[error("the candidate's focal length must be a positive finite number of pixels (got {0})")]
    BadFocal(f64),
}
