//! How well the detections' `confidence` predicts correctness: one row per detection (its error
//! to the nearest ground-truth object of its model), the reliability diagram (confidence bins
//! against the share correct) and the two figures the confidence targets name (docs/METHOD.md): of the
//! top detections at confidence ≥ 0.5, the share correct; of the correct tops, the share at ≥ 0.5.
//!
//! "Correct" is the symmetric Eq. 9 error below [`super::TOP1_THRESHOLD`] (0.1) when the figures
//! are symmetric, the plain one otherwise. A detection in an image without an object of its model
//! (a photo without the object) is wrong.

use super::{EvalImage, EvalModel, TOP1_THRESHOLD, pose_error, symmetric_pose_error};
use crate::geometry::Real;
use std::collections::BTreeMap;

pub use crate::score::confidence::FOUND_CONFIDENCE;

/// One detection with its error.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DetectionRow {
    /// The image file of the ground truth.
    pub image: String,
    /// The detection's model.
    pub model: String,
    /// Its place among the image's detections of that model (0 = the top).
    pub rank: usize,
    /// Its score.
    pub score: Real,
    /// The best score among the other detections of that model in the image.
    pub best_other: Option<Real>,
    /// Its confidence, when the file carries one.
    pub confidence: Option<Real>,
    /// Eq. 9 (symmetric when asked) to the nearest object of its model; `None` when the image has
    /// none.
    pub error: Option<Real>,
}

impl DetectionRow {
    /// Whether the pose is correct (error below 0.1).
    pub fn correct(&self) -> bool {
        self.error.is_some_and(|e| e < TOP1_THRESHOLD)
    }
}

/// Every detection of every image, in file order. Detections of models missing from `models` (no
/// ground truth names them) get no error.
pub fn detection_rows(
    images: &[EvalImage],
    models: &BTreeMap<String, EvalModel>,
    symmetric: bool,
) -> Vec<DetectionRow> {
    let mut rows = Vec::new();
    for im in images {
        let mut seen = BTreeMap::<&str, usize>::new();
        for d in &im.detections.detections {
            let rank = seen.entry(&d.model).or_insert(0);
            let best_other = im
                .detections
                .detections
                .iter()
                .filter(|o| o.model == d.model && !std::ptr::eq(*o, d))
                .map(|o| o.score)
                .reduce(Real::max);
            let error = models.get(&d.model).and_then(|m| {
                im.truth
                    .objects
                    .iter()
                    .filter(|o| o.model == d.model)
                    .map(|o| {
                        if symmetric {
                            symmetric_pose_error(&m.vertices, &m.symmetry, &d.pose, &o.pose)
                        } else {
                            pose_error(&m.vertices, &d.pose, &o.pose)
                        }
                    })
                    .reduce(Real::min)
            });
            rows.push(DetectionRow {
                image: im.truth.image.clone(),
                model: d.model.clone(),
                rank: *rank,
                score: d.score,
                best_other,
                confidence: d.confidence,
                error,
            });
            *rank += 1;
        }
    }
    rows
}

/// One bin of the reliability diagram.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Bin {
    /// Its confidence range [lo, hi) (the last bin includes 1).
    pub lo: Real,
    /// See `lo`.
    pub hi: Real,
    /// Detections in it.
    pub count: usize,
    /// Their mean confidence (0 when empty).
    pub mean_confidence: Real,
    /// The share of them correct (0 when empty).
    pub correct: Real,
}

/// The reliability of the confidence over a set of detections.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Reliability {
    /// Ten bins of width 0.1 over every detection with a confidence.
    pub bins: Vec<Bin>,
    /// Top detections (rank 0) with a confidence.
    pub tops: usize,
    /// Of them, correct.
    pub tops_correct: usize,
    /// Of them, at or above [`FOUND_CONFIDENCE`].
    pub tops_found: usize,
    /// Of those, correct.
    pub tops_found_correct: usize,
    /// Brier score over every detection with a confidence (mean squared error of the probability).
    pub brier: Real,
}

impl Reliability {
    /// The share of found tops that are correct (`None` without found tops). Target: ≥ 0.9.
    pub fn precision(&self) -> Option<Real> {
        (self.tops_found > 0).then(|| self.tops_found_correct as Real / self.tops_found as Real)
    }
    /// The share of correct tops that are found (`None` without correct tops). Target: ≥ 0.6.
    pub fn recall(&self) -> Option<Real> {
        (self.tops_correct > 0).then(|| self.tops_found_correct as Real / self.tops_correct as Real)
    }

    /// A short text: the two target figures and the diagram's non-empty bins.
    pub fn table(&self) -> String {
        let pct = |v: Option<Real>| v.map_or("-".to_owned(), |v| format!("{:.0} %", 100.0 * v));
        let mut s = format!(
            "confidence: {} of {} tops found (≥ {FOUND_CONFIDENCE}), {} of them correct ({}); {} correct tops, {} found ({}); Brier {:.3}\n",
            self.tops_found,
            self.tops,
            self.tops_found_correct,
            pct(self.precision()),
            self.tops_correct,
            self.tops_found_correct,
            pct(self.recall()),
            self.brier,
        );
        s.push_str("bin        count  mean conf  correct\n");
        for b in self.bins.iter().filter(|b| b.count > 0) {
            s.push_str(&format!(
                "{:.1}-{:.1}  {:>7}  {:>9.3}  {:>7.3}\n",
                b.lo, b.hi, b.count, b.mean_confidence, b.correct
            ));
        }
        s
    }
}

/// The reliability of the rows' confidences; `None` when no row carries one.
pub fn reliability(rows: &[DetectionRow]) -> Option<Reliability> {
    let with: Vec<(&DetectionRow, Real)> = rows
        .iter()
        .filter_map(|r| r.confidence.map(|c| (r, c)))
        .collect();
    if with.is_empty() {
        return None;
    }
    let mut bins: Vec<Bin> = (0..10)
        .map(|k| Bin {
            lo: k as Real / 10.0,
            hi: (k + 1) as Real / 10.0,
            count: 0,
            mean_confidence: 0.0,
            correct: 0.0,
        })
        .collect();
    let mut brier = 0.0;
    for &(r, c) in &with {
        let b = &mut bins[((c * 10.0) as usize).min(9)];
        let y = if r.correct() { 1.0 } else { 0.0 };
        b.count += 1;
        b.mean_confidence += c;
        b.correct += y;
        brier += (c - y) * (c - y);
    }
    for b in &mut bins {
        if b.count > 0 {
            b.mean_confidence /= b.count as Real;
            b.correct /= b.count as Real;
        }
    }
    let tops: Vec<(bool, bool)> = with
        .iter()
        .filter(|(r, _)| r.rank == 0)
        .map(|&(r, c)| (r.correct(), c >= FOUND_CONFIDENCE))
        .collect();
    Some(Reliability {
        bins,
        tops: tops.len(),
        tops_correct: tops.iter().filter(|t| t.0).count(),
        tops_found: tops.iter().filter(|t| t.1).count(),
        tops_found_correct: tops.iter().filter(|t| t.0 && t.1).count(),
        brier: brier / with.len() as Real,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(rank: usize, confidence: Real, error: Option<Real>) -> DetectionRow {
        DetectionRow {
            image: "a.png".into(),
            model: "m.glb".into(),
            rank,
            score: 0.0,
            best_other: None,
            confidence: Some(confidence),
            error,
        }
    }

    #[test]
    fn reliability_counts_tops_and_bins() {
        let rows = vec![
            row(0, 0.9, Some(0.02)), // found, correct
            row(1, 0.2, Some(0.5)),
            row(0, 0.7, Some(0.3)),  // found, wrong
            row(0, 0.3, Some(0.05)), // correct, not found
            row(0, 0.95, None),      // found on a photo without the object
        ];
        let r = reliability(&rows).unwrap();
        assert_eq!(
            (r.tops, r.tops_correct, r.tops_found, r.tops_found_correct),
            (4, 2, 3, 1)
        );
        assert_eq!(r.precision(), Some(1.0 / 3.0));
        assert_eq!(r.recall(), Some(0.5));
        assert_eq!(r.bins[9].count, 2);
        assert!((r.bins[9].mean_confidence - 0.925).abs() < 1e-12);
        assert_eq!(r.bins[9].correct, 0.5);
        assert_eq!(r.bins.iter().map(|b| b.count).sum::<usize>(), 5);
        let brier = (0.01 + 0.04 + 0.49 + 0.49 + 0.9025) / 5.0;
        assert!((r.brier - brier).abs() < 1e-12, "{}", r.brier);
        assert!(
            reliability(&[DetectionRow {
                confidence: None,
                ..row(0, 0.0, None)
            }])
            .is_none()
        );
    }
}
