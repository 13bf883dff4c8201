//! What the pipeline outputs for one image: its [`Detections`], each a model's pose, focal length,
//! score and box ([`Detection`], [`BBox`]). The session builds them; the JSON file format, its readers
//! and writers (which validate every value) are the evaluator's ([`crate::eval::contract`]).

use crate::geometry::Real;
use crate::geometry::camera::ModelToCamera;
use std::collections::BTreeMap;

/// The largest magnitude accepted for a translation component (metres) or a pixel coordinate.
/// Anything larger is a units mistake or a corrupted file. Default: 1e6.
pub const MAX_MAGNITUDE: Real = 1e6;

/// An axis-aligned box in pixels, `x0 ≤ x1`, `y0 ≤ y1`, on the continuous image plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BBox {
    /// Left.
    pub x0: Real,
    /// Top.
    pub y0: Real,
    /// Right.
    pub x1: Real,
    /// Bottom.
    pub y1: Real,
}

impl BBox {
    /// A box from `[x0, y0, x1, y1]`, or `None` when a number is not finite, too large, or the box is
    /// inverted.
    pub fn from_array(b: [Real; 4]) -> Option<Self> {
        if !b.iter().all(|v| v.is_finite() && v.abs() <= MAX_MAGNITUDE)
            || b[2] < b[0]
            || b[3] < b[1]
        {
            return None;
        }
        Some(Self {
            x0: b[0],
            y0: b[1],
            x1: b[2],
            y1: b[3],
        })
    }
    /// `[x0, y0, x1, y1]`.
    pub fn to_array(&self) -> [Real; 4] {
        [self.x0, self.y0, self.x1, self.y1]
    }
    /// Area in square pixels (continuous: `(x1 − x0)·(y1 − y0)`, no VOC "+1").
    pub fn area(&self) -> Real {
        (self.x1 - self.x0) * (self.y1 - self.y0)
    }
    /// Intersection over union; 0 when both boxes are empty.
    pub fn iou(&self, other: &BBox) -> Real {
        let w = (self.x1.min(other.x1) - self.x0.max(other.x0)).max(0.0);
        let h = (self.y1.min(other.y1) - self.y0.max(other.y0)).max(0.0);
        let inter = w * h;
        let union = self.area() + other.area() - inter;
        if union > 0.0 { inter / union } else { 0.0 }
    }
}

/// The detections of one image, best first.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Detections {
    /// The detections.
    pub detections: Vec<Detection>,
    /// Milliseconds per pipeline stage.
    pub timings_ms: BTreeMap<String, Real>,
    /// Where the focal length came from: `"given"`, `"exif"` or `"estimated"` (JSON
    /// `focal_source`, omitted when unknown).
    pub focal_source: Option<String>,
    /// Whether the run was stopped before its end and these are the best verified so far
    /// ([`crate::session::Session::stop`]; JSON `stopped: true`, omitted when false).
    pub stopped: bool,
}

/// One detection.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// The model's file name.
    pub model: String,
    /// The score: higher is better.
    pub score: Real,
    /// The estimated model-to-camera pose (JSON `R`, `t`).
    pub pose: ModelToCamera,
    /// Estimated focal length in pixels (JSON `f`).
    pub focal_px: Real,
    /// The box of the projected model in pixels.
    pub bbox: BBox,
    /// The calibrated probability in [0, 1] that the pose is correct (symmetric Eq. 9 below 0.1;
    /// `score::confidence`); `None` in files written before it existed (JSON `confidence`, left
    /// out when `None`).
    pub confidence: Option<Real>,
}
