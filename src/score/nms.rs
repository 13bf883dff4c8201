//! Greedy non-maximum suppression over scored candidates (docs/METHOD.md, Search step 4).
//!
//! Candidates are visited best score first; one is kept unless a kept candidate is *the same
//! detection*: its pose is within [`NmsOptions::max_pose_error`] of it by Eq. 9 (measured with the
//! kept, better pose as the reference), **or** their projected boxes overlap by more than
//! [`NmsOptions::max_iou`]. The pose test merges near-duplicate poses of one object; the box test
//! merges different poses explaining the same image region (a flipped or off-by-a-shelf pose of the
//! same object), so several instances of a model stay separate only when they occupy different
//! parts of the image. Ties in score keep the lower index first (stable), so the result is a pure
//! function of the input.

use crate::geometry::Point3;
use crate::geometry::pose_error::pose_error;
use crate::score::features::Proposal;

/// Thresholds of [`non_maximum_suppression`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NmsOptions {
    /// Suppress a candidate whose Eq. 9 error to a kept one is below this. Default: 0.1.
    pub max_pose_error: f64,
    /// Suppress a candidate whose box IoU with a kept one is above this. Default: 0.5.
    pub max_iou: f64,
    /// Keep at most this many. Default: 100.
    pub max_kept: usize,
    /// A candidate is suppressed by box overlap only once this many kept candidates overlap it
    /// (1: the first; more keep several poses per image region, so that a wrong pose scored first
    /// cannot remove the right one before a later, better score sees both). Default: 1.
    pub max_overlapping: usize,
}

impl Default for NmsOptions {
    fn default() -> Self {
        Self {
            max_pose_error: 0.1,
            max_iou: 0.5,
            max_kept: 100,
            max_overlapping: 1,
        }
    }
}

/// A candidate with its score and its projected box `[x0, y0, x1, y1]` in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scored {
    /// The candidate.
    pub candidate: Proposal,
    /// Its score (higher is better).
    pub score: f64,
    /// Its projected box in pixels.
    pub bbox: [f64; 4],
}

/// Intersection over union of two boxes `[x0, y0, x1, y1]` (0 when either is empty).
pub fn box_iou(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let iw = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let ih = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let area = |r: &[f64; 4]| (r[2] - r[0]).max(0.0) * (r[3] - r[1]).max(0.0);
    let union = area(a) + area(b) - inter;
    if union > 0.0 { inter / union } else { 0.0 }
}

/// The indices of the kept candidates, best first (module docs). `vertices` are the model's
/// vertices for Eq. 9 (a subsample is fine). NaN scores sort last.
pub fn non_maximum_suppression(
    items: &[Scored],
    vertices: &[Point3],
    options: &NmsOptions,
) -> Vec<usize> {
    let mut order: Vec<usize> = (0..items.len()).collect();
    let key = |i: usize| {
        if items[i].score.is_nan() {
            f64::NEG_INFINITY
        } else {
            items[i].score
        }
    };
    order.sort_by(|&a, &b| key(b).total_cmp(&key(a)).then(a.cmp(&b)));
    let mut kept: Vec<usize> = Vec::new();
    for i in order {
        if kept.len() >= options.max_kept {
            break;
        }
        let c = &items[i];
        let same_pose = kept.iter().any(|&k| {
            pose_error(vertices, &c.candidate.pose, &items[k].candidate.pose)
                < options.max_pose_error
        });
        let overlapping = kept
            .iter()
            .filter(|&&k| box_iou(&items[k].bbox, &c.bbox) > options.max_iou)
            .count();
        let duplicate = same_pose || overlapping >= options.max_overlapping.max(1);
        if !duplicate {
            kept.push(i);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::camera::ModelToCamera;
    use crate::geometry::{Matrix3, Vector3};

    fn at(x: f64, score: f64, bbox: [f64; 4]) -> Scored {
        let pose = ModelToCamera::new(Matrix3::identity(), Vector3::new(x, 0.0, 5.0)).unwrap();
        Scored {
            candidate: Proposal {
                pose,
                focal_px: 500.0,
            },
            score,
            bbox,
        }
    }

    #[test]
    fn keeps_the_best_of_each_cluster() {
        let v = vec![Point3::new(0.5, 0.0, 0.0), Point3::new(-0.5, 0.0, 0.0)];
        let items = [
            at(0.0, 1.0, [0.0, 0.0, 10.0, 10.0]),
            at(0.01, 2.0, [50.0, 50.0, 60.0, 60.0]), // near-duplicate pose of 0, better: kept, 0 dropped
            at(3.0, 0.5, [1.0, 0.0, 11.0, 10.0]), // far pose but its box overlaps 0's … 0 is gone, kept
            at(3.0, 0.4, [1.0, 1.0, 11.0, 11.0]), // same box as 2: dropped
            at(-3.0, 0.1, [200.0, 0.0, 210.0, 10.0]),
        ];
        assert_eq!(
            non_maximum_suppression(&items, &v, &NmsOptions::default()),
            vec![1, 2, 4]
        );
        // Two per region: 3 still goes (it has 2's pose), 0 by 1's pose; a 3 with its own pose stays.
        let two = NmsOptions {
            max_overlapping: 2,
            ..NmsOptions::default()
        };
        assert_eq!(non_maximum_suppression(&items, &v, &two), vec![1, 2, 4]);
        let shifted = [
            items[0],
            items[1],
            items[2],
            at(2.0, 0.4, [1.0, 1.0, 11.0, 11.0]),
            items[4],
        ];
        assert_eq!(
            non_maximum_suppression(&shifted, &v, &NmsOptions::default()),
            vec![1, 2, 4]
        );
        assert_eq!(
            non_maximum_suppression(&shifted, &v, &two),
            vec![1, 2, 3, 4]
        );
        assert!((box_iou(&[0.0, 0.0, 2.0, 2.0], &[1.0, 0.0, 3.0, 2.0]) - 1.0 / 3.0).abs() < 1e-12);
    }
}
