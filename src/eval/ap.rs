//! PASCAL-VOC average precision (Everingham et al., "The PASCAL Visual Object Classes Challenge",
//! IJCV 2010; the all-point interpolated AP of VOC2010 onwards, `VOCevaldet.m`/`VOCap.m`).
//!
//! One model ("class") at a time:
//! 1. Its detections from all images are ranked by score, highest first. Ties are broken by the
//!    image's position in the evaluated list (the CLI sorts images by file name), then by the
//!    detection's position in its file; each tied detection is its own point on the curve (as
//!    VOCevaldet's stable sort does).
//! 2. Greedily down the ranking, a detection is compared with every ground-truth object of the same
//!    model in its image, and the best one is taken (least pose error, or highest IoU; ties to the
//!    first object). It is a true positive when that best object passes the threshold and is not
//!    yet matched; a duplicate (best object already matched) or a miss is a false positive. As in
//!    VOC, a duplicate is not re-matched to a second-best object.
//! 3. precision/recall after each detection; precision is made monotone from the right and AP is
//!    the area under the step curve: `Σ (r_i − r_{i−1}) · max_{j ≥ i} p_j`.
//!
//! A detection of a model absent from its image has no object to match and is a false positive for
//! its model's AP, which is how "a detection of the wrong model" counts against the detector.

use crate::geometry::Real;

/// One detection of the model being evaluated, with its comparison to each ground-truth object of
/// that model in its image.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranked {
    /// Score (higher is better).
    pub score: Real,
    /// Position of the image in the evaluated list (the first tie-breaker).
    pub image: usize,
    /// Position of the detection in its image's file (the second tie-breaker).
    pub index: usize,
    /// `(object id, value)` for each ground-truth object of the model in the image; object ids
    /// are unique over all images and below the number of objects passed to [`average_precision`].
    pub candidates: Vec<(usize, Real)>,
}

/// When a detection's comparison value makes it correct.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Criterion {
    /// The value is a pose error; correct when strictly below the threshold.
    ErrorBelow(Real),
    /// The value is an IoU; correct when at least the threshold.
    IouAtLeast(Real),
}

impl Criterion {
    fn better(&self, a: Real, b: Real) -> bool {
        match self {
            Self::ErrorBelow(_) => a < b,
            Self::IouAtLeast(_) => a > b,
        }
    }
    fn passes(&self, v: Real) -> bool {
        match *self {
            Self::ErrorBelow(t) => v < t,
            Self::IouAtLeast(t) => v >= t,
        }
    }
}

/// Sorts detections into the ranking order of the module docs.
pub fn rank(detections: &mut [Ranked]) {
    detections.sort_by(|a, b| {
        b.score
            .total_cmp(&a.score)
            .then(a.image.cmp(&b.image))
            .then(a.index.cmp(&b.index))
    });
}

/// True (`true`) or false positive for each detection, in ranking order (the input is ranked
/// first). `objects` is the number of ground-truth objects of the model over all images.
pub fn match_detections(detections: &[Ranked], objects: usize, criterion: Criterion) -> Vec<bool> {
    let mut ranked = detections.to_vec();
    rank(&mut ranked);
    let mut matched = vec![false; objects];
    ranked
        .iter()
        .map(|d| {
            let mut best: Option<(usize, Real)> = None;
            for &(id, v) in &d.candidates {
                if best.is_none_or(|(_, bv)| criterion.better(v, bv)) {
                    best = Some((id, v));
                }
            }
            match best {
                Some((id, v)) if criterion.passes(v) => match matched.get_mut(id) {
                    Some(m) if !*m => {
                        *m = true;
                        true
                    }
                    _ => false,
                },
                _ => false,
            }
        })
        .collect()
}

/// VOC2010+ AP from true/false positives in ranking order and the number of ground-truth objects.
/// `None` when there are no objects (AP undefined).
pub fn ap_from_matches(tp: &[bool], objects: usize) -> Option<Real> {
    if objects == 0 {
        return None;
    }
    let n = objects as Real;
    let (mut tps, mut fps) = (0.0, 0.0);
    let mut recall = vec![0.0];
    let mut precision = vec![0.0];
    for &t in tp {
        if t {
            tps += 1.0
        } else {
            fps += 1.0
        }
        recall.push(tps / n);
        precision.push(tps / (tps + fps));
    }
    recall.push(1.0);
    precision.push(0.0);
    for i in (0..precision.len() - 1).rev() {
        precision[i] = precision[i].max(precision[i + 1]);
    }
    Some(
        (1..recall.len())
            .map(|i| (recall[i] - recall[i - 1]) * precision[i])
            .sum(),
    )
}

/// AP of `detections` against `objects` ground-truth objects under `criterion`.
pub fn average_precision(
    detections: &[Ranked],
    objects: usize,
    criterion: Criterion,
) -> Option<Real> {
    ap_from_matches(&match_detections(detections, objects, criterion), objects)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det(score: Real, image: usize, index: usize, candidates: Vec<(usize, Real)>) -> Ranked {
        Ranked {
            score,
            image,
            index,
            candidates,
        }
    }

    #[test]
    fn the_area_under_a_known_curve() {
        // Ranking: TP, FP, TP, FP with 3 objects (one never found).
        // Recall 1/3, 1/3, 2/3, 2/3; precision 1, 1/2, 2/3, 1/2.
        // Monotone precision at the recall steps: 1 (to 1/3), 2/3 (to 2/3): AP = 1/3 + 2/9 = 5/9.
        assert!(
            (ap_from_matches(&[true, false, true, false], 3).unwrap() - 5.0 / 9.0).abs() < 1e-15
        );
        assert_eq!(ap_from_matches(&[], 2), Some(0.0));
        assert_eq!(ap_from_matches(&[true], 0), None);
        assert_eq!(ap_from_matches(&[true, true], 2), Some(1.0));
        // A false positive first: precision 0, 1/2, 2/3 → AP = 1/2·2/3 + 1/2·2/3 = 2/3.
        assert!((ap_from_matches(&[false, true, true], 2).unwrap() - 2.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn a_ranking_with_ties_duplicates_wrong_models_and_misses() {
        // Objects: 0 and 1 in image 0, 2 in image 1, 3 in image 2 (never detected well).
        // Pose errors against each object of the model in the detection's image.
        let dets = vec![
            det(0.9, 0, 0, vec![(0, 0.02), (1, 0.5)]), // TP (object 0)
            det(0.9, 0, 1, vec![(0, 0.03), (1, 0.4)]), // tie, after the first: duplicate of 0 → FP
            det(0.8, 3, 0, vec![]),                    // an image without this model: FP
            det(0.7, 1, 0, vec![(2, 0.09)]),           // TP (object 2)
            det(0.7, 0, 2, vec![(0, 0.6), (1, 0.08)]), // tie at 0.7, image 0 before image 1: TP (object 1)
            det(0.5, 2, 0, vec![(3, 0.3)]),            // too far: FP
        ];
        // Ranked: TP, FP, FP, TP(obj 1, image 0), TP(obj 2), FP.
        let tp = match_detections(&dets, 4, Criterion::ErrorBelow(0.1));
        assert_eq!(tp, [true, false, false, true, true, false]);
        // recall 1/4, 1/4, 1/4, 2/4, 3/4, 3/4; precision 1, 1/2, 1/3, 1/2, 3/5, 1/2.
        // Monotone: 1 on (0, 1/4], 3/5 on (1/4, 3/4]: AP = 1/4 + 2/4·3/5 = 0.55.
        let ap = average_precision(&dets, 4, Criterion::ErrorBelow(0.1)).unwrap();
        assert!((ap - 0.55).abs() < 1e-15, "{ap}");
        // At 0.05 only the first is right: AP = 1/4.
        let ap = average_precision(&dets, 4, Criterion::ErrorBelow(0.05)).unwrap();
        assert!((ap - 0.25).abs() < 1e-15, "{ap}");
        // At 0.5 (IoU-like direction reversed does not apply here): errors < 0.5 everywhere except 0.6.
        // Ranked: TP(0), dup FP, FP, TP(obj 1: best 0.08), TP(2), TP(3): AP = 1/4 + 3/4·4/6 = 0.75.
        let ap = average_precision(&dets, 4, Criterion::ErrorBelow(0.5)).unwrap();
        assert!((ap - 0.75).abs() < 1e-15, "{ap}");
    }

    #[test]
    fn iou_matching_takes_the_largest_overlap() {
        let dets = vec![
            det(1.0, 0, 0, vec![(0, 0.55), (1, 0.85)]),
            det(0.5, 0, 1, vec![(0, 0.6), (1, 0.9)]),
        ];
        // Both pick object 1 (largest IoU); the second is a duplicate even though object 0 passes 0.5.
        assert_eq!(
            match_detections(&dets, 2, Criterion::IouAtLeast(0.5)),
            [true, false]
        );
        assert_eq!(
            average_precision(&dets, 2, Criterion::IouAtLeast(0.5)),
            Some(0.5)
        );
        assert_eq!(
            match_detections(&dets, 2, Criterion::IouAtLeast(0.95)),
            [false, false]
        );
    }
}
