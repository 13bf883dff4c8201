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

/// The box overlap above which two detections of *different* models are taken to explain the same
/// object region (see [`one_model_per_region`]). Default: 0.5.
///
/// Why 0.5: it is the PASCAL VOC criterion by which a detection and an object are the same object,
/// and the per-model NMS's box test ([`crate::score`]'s `NmsOptions::max_iou`), so "the same
/// region" means one thing across the crate. Two pieces of furniture side by side overlap far less;
/// a small one in front of a large one (a chair before a table, a box on a shelf), its box inside the
/// other's, gives the ratio of their areas, below 0.5 once it covers less than half the other's box,
/// so both stay. What it removes is a model's pose laid over another model's object (a shelf's outline
/// found on a bookcase of about the same size), which is what one model explaining the region means.
pub const CROSS_MODEL_MAX_IOU: Real = 0.5;

/// The detections of several models on one photo, each region explained by one model: visited best
/// score first, a detection is dropped when its box overlaps a kept detection of **another** model
/// by more than `max_iou` (IoU, [`BBox::iou`]); detections of the same model never suppress each
/// other (the per-model NMS already chose them). Greedy against the kept ones only, as NMS is: a
/// dropped detection suppresses nothing. Returns the kept detections best first; equal scores keep
/// their input order (stable), so the result is a pure function of the input. The native CLI
/// (`finepose detect` with several `--model`) and the page (wasm `mergeDetections`) both apply it,
/// with [`CROSS_MODEL_MAX_IOU`].
pub fn one_model_per_region(mut detections: Vec<Detection>, max_iou: Real) -> Vec<Detection> {
    detections.sort_by(|x, y| y.score.total_cmp(&x.score));
    let mut kept: Vec<Detection> = Vec::with_capacity(detections.len());
    for d in detections {
        let explained = kept
            .iter()
            .any(|k| k.model != d.model && k.bbox.iou(&d.bbox) > max_iou);
        if !explained {
            kept.push(d);
        }
    }
    kept
}

impl Detections {
    /// One photo's detections from the runs of several models, as `finepose detect --model A
    /// --model B` writes them: `parts` holds each model's own detections (its name first), in run
    /// order, of `models` models in all (a run stopped early has fewer parts: the rest were skipped).
    /// The detections go through [`one_model_per_region`] with [`CROSS_MODEL_MAX_IOU`]; the timings
    /// add up per stage, named `"stage (model)"` when there are several models (the CLI's keys); the
    /// focal length's source is the first part's (every model of a run has the same); `stopped` when
    /// a part was stopped or a model skipped.
    pub fn merge_models(parts: Vec<(String, Detections)>, models: usize) -> Detections {
        let stopped = parts.len() < models || parts.iter().any(|(_, d)| d.stopped);
        let focal_source = parts.iter().find_map(|(_, d)| d.focal_source.clone());
        let mut timings_ms = BTreeMap::new();
        let mut detections = Vec::new();
        for (name, part) in parts {
            for (stage, ms) in part.timings_ms {
                let key = if models > 1 {
                    format!("{stage} ({name})")
                } else {
                    stage
                };
                *timings_ms.entry(key).or_default() += ms;
            }
            detections.extend(part.detections);
        }
        Detections {
            detections: one_model_per_region(detections, CROSS_MODEL_MAX_IOU),
            timings_ms,
            focal_source,
            stopped,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det(model: &str, score: Real, bbox: [Real; 4]) -> Detection {
        Detection {
            model: model.to_owned(),
            score,
            pose: ModelToCamera::identity(),
            focal_px: 700.0,
            bbox: BBox::from_array(bbox).expect("a valid box"),
            confidence: None,
        }
    }

    fn names(d: &[Detection]) -> Vec<(String, Real)> {
        d.iter().map(|d| (d.model.clone(), d.score)).collect()
    }

    #[test]
    fn overlapping_boxes_of_two_models_keep_the_better_scored() {
        // [0,0,10,10] and [2,0,12,10]: IoU 80 / 120 = 0.667.
        let a = det("kallax.glb", 1.0, [0.0, 0.0, 10.0, 10.0]);
        let b = det("billy.glb", 2.0, [2.0, 0.0, 12.0, 10.0]);
        assert!(a.bbox.iou(&b.bbox) > CROSS_MODEL_MAX_IOU);
        let kept = one_model_per_region(vec![a.clone(), b.clone()], CROSS_MODEL_MAX_IOU);
        assert_eq!(names(&kept), vec![("billy.glb".to_owned(), 2.0)]);
        // Whichever comes first in the input.
        let kept = one_model_per_region(vec![b, a], CROSS_MODEL_MAX_IOU);
        assert_eq!(names(&kept), vec![("billy.glb".to_owned(), 2.0)]);
    }

    #[test]
    fn detections_of_one_model_never_suppress_each_other() {
        let a = det("kallax.glb", 1.0, [0.0, 0.0, 10.0, 10.0]);
        let b = det("kallax.glb", 2.0, [0.0, 0.0, 10.0, 10.0]);
        let kept = one_model_per_region(vec![a, b], CROSS_MODEL_MAX_IOU);
        assert_eq!(
            names(&kept),
            vec![
                ("kallax.glb".to_owned(), 2.0),
                ("kallax.glb".to_owned(), 1.0)
            ]
        );
    }

    #[test]
    fn disjoint_and_slightly_overlapping_boxes_are_both_kept() {
        let a = det("kallax.glb", 1.0, [0.0, 0.0, 10.0, 10.0]);
        let b = det("billy.glb", 2.0, [20.0, 0.0, 30.0, 10.0]);
        // IoU exactly at the line is kept (the rule drops above it): [0,0,10,10] and [0,0,20,10] give 0.5.
        let c = det("lack.glb", 0.5, [0.0, 0.0, 20.0, 10.0]);
        assert_eq!(a.bbox.iou(&c.bbox), 0.5);
        let kept = one_model_per_region(vec![a, b, c], CROSS_MODEL_MAX_IOU);
        assert_eq!(
            names(&kept),
            vec![
                ("billy.glb".to_owned(), 2.0),
                ("kallax.glb".to_owned(), 1.0),
                ("lack.glb".to_owned(), 0.5)
            ]
        );
    }

    #[test]
    fn a_dropped_detection_suppresses_nothing() {
        // b (billy) is dropped by a (kallax); c (lack) overlaps b only, so it stays; d (lack) overlaps a.
        let a = det("kallax.glb", 3.0, [0.0, 0.0, 10.0, 10.0]);
        let b = det("billy.glb", 2.0, [3.0, 0.0, 13.0, 10.0]);
        let c = det("lack.glb", 1.0, [5.0, 0.0, 15.0, 10.0]);
        let d = det("lack.glb", 0.5, [1.0, 0.0, 11.0, 10.0]);
        assert!(
            a.bbox.iou(&b.bbox) > 0.5 && b.bbox.iou(&c.bbox) > 0.5 && a.bbox.iou(&c.bbox) < 0.5
        );
        let kept = one_model_per_region(vec![d, c, b, a], CROSS_MODEL_MAX_IOU);
        assert_eq!(
            names(&kept),
            vec![("kallax.glb".to_owned(), 3.0), ("lack.glb".to_owned(), 1.0)]
        );
    }

    #[test]
    fn merged_model_results_are_the_cli_s() {
        let part = |model: &str, score, bbox, stopped| {
            (
                model.to_owned(),
                Detections {
                    detections: vec![det(model, score, bbox)],
                    timings_ms: BTreeMap::from([("image".to_owned(), 10.0)]),
                    focal_source: Some("given".to_owned()),
                    stopped,
                },
            )
        };
        let a = part("kallax.glb", 1.0, [0.0, 0.0, 10.0, 10.0], false);
        let b = part("billy.glb", 2.0, [1.0, 0.0, 11.0, 10.0], false);
        let c = part("lack.glb", 0.5, [50.0, 0.0, 60.0, 10.0], false);
        let m = Detections::merge_models(vec![a.clone(), b.clone(), c], 3);
        assert_eq!(
            names(&m.detections),
            vec![("billy.glb".to_owned(), 2.0), ("lack.glb".to_owned(), 0.5)]
        );
        assert_eq!(
            m.timings_ms.keys().collect::<Vec<_>>(),
            [
                "image (billy.glb)",
                "image (kallax.glb)",
                "image (lack.glb)"
            ]
        );
        assert_eq!(m.focal_source.as_deref(), Some("given"));
        assert!(!m.stopped);
        // A model skipped (a Stop before its turn), or a part stopped: the whole is stopped.
        assert!(Detections::merge_models(vec![a.clone(), b.clone()], 3).stopped);
        let stopped = part("lack.glb", 0.5, [50.0, 0.0, 60.0, 10.0], true);
        assert!(Detections::merge_models(vec![a.clone(), b, stopped], 3).stopped);
        // One model: its detections and timings as they are.
        let one = Detections::merge_models(vec![a.clone()], 1);
        assert_eq!(one, a.1);
    }
}
