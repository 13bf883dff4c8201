//! The pose error of Eq. 9, as the evaluator uses it. The geometry lives in
//! [`crate::geometry::pose_error`] (the pipeline's NMS and search measure with it too); this module
//! re-exports it under the evaluator's name.

pub use crate::geometry::pose_error::pose_error;
