//! What a finished session answers for teaching (issue 29): the score of any pose the user sets, by
//! the same code that verified the detections ([`Session::score_pose`]); a refinement from it
//! ([`Session::snap_pose`]); every verified candidate with its verification features, for the
//! ablation of the score's terms ([`Session::verified_candidates`]); and how far down the candidate search's
//! own order the first candidate near a detection came ([`Session::search_errors`], the paper's
//! Fig. 7 on one photo).

use super::scoring::{Of, ScoreJob};
use super::weights::VERIFY_DIM;
use super::{ScoredCandidate, Session, SessionError, stage_err};
use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera};
use crate::geometry::pose_error::pose_error;
use crate::score::Proposal;
use crate::score::refine::refine_pose;

/// The inlier radius of a correspondence at full resolution, pixels: a detection at a pyramid level
/// of scale `s` counts within `INLIER_RADIUS_PX / s`, clamped to 6–48 px (as RANSAC counts them).
const INLIER_RADIUS_PX: f64 = 10.0;

/// The entries of [`Session::verification_features`] that need G(P) (the HOG cosines, region,
/// chamfers, texture) or the SVM score of Eq. 1: what [`Session::quick_pose_features`] leaves to
/// [`Session::score_pose`].
pub const PENDING_TERMS: [usize; 9] = [3, 4, 5, 6, 7, 8, 9, 10, 12];

/// The terms of a pose one render gives ([`Session::quick_pose_features`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuickPoseScore {
    /// [`Session::verification_features`] of the pose, the entries of [`PENDING_TERMS`] 0.
    pub features: [f64; VERIFY_DIM],
    /// The correspondences that agree with the pose ([`Session::inliers_at`]).
    pub inliers: usize,
}

/// A pose scored as a verification scores a refined candidate ([`Session::score_pose`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseScore {
    /// The pose's G(P), SVM score, coverages and contrast; `inliers` counted at the pose.
    pub candidate: ScoredCandidate,
    /// [`Session::verification_features`] of the pose.
    pub features: [f64; VERIFY_DIM],
    /// The verification score (the reported score's scale): the session's weights over `features`.
    pub score: f64,
}

impl Session {
    /// Whether the run has finished (a teaching question reads its photo features), else why not.
    fn check_finished(&self) -> Result<(), SessionError> {
        if self.result.is_none() || self.features.is_none() {
            return Err(stage_err("teaching")(
                &"the run has not finished: run the detection first",
            ));
        }
        Ok(())
    }

    /// The correspondences that agree with `pose`, counted as RANSAC counts them: within one band of
    /// pyramid scales (a seed group's, a level and its neighbours half an octave either side), at most
    /// one per 3D point, its nearest detection within the level's inlier radius; the band with the
    /// most, and their mean distance in pixels.
    pub fn inliers_at(&self, pose: &ModelToCamera, focal_px: f64) -> (usize, f64) {
        let (w, h) = self.size();
        let Ok(intrinsics) = Intrinsics::new(focal_px, w, h) else {
            return (0, 0.0);
        };
        let cam = Camera {
            intrinsics,
            pose: *pose,
        };
        // Each hit's distance to the pose's projection of its point, where within its radius.
        let near: Vec<(usize, f32, f64)> = self
            .detections2d
            .iter()
            .filter_map(|hit| {
                let d = (cam.project(&hit.model_xyz)? - hit.pixel).norm();
                let radius = (INLIER_RADIUS_PX / f64::from(hit.scale)).clamp(6.0, 48.0);
                (d <= radius).then_some((hit.point, hit.scale, d))
            })
            .collect();
        let step = crate::geometry::det::pow(
            2.0,
            1.5 / crate::detect::pyramid_params().levels_per_octave as f64,
        ) as f32;
        let mut scales: Vec<f32> = near.iter().map(|n| n.1).collect();
        scales.sort_by(f32::total_cmp);
        scales.dedup();
        let mut best = (0, 0.0);
        for sc in scales {
            let mut points: std::collections::BTreeMap<usize, f64> = Default::default();
            for &(point, scale, d) in &near {
                if scale >= sc / step && scale <= sc * step {
                    let e = points.entry(point).or_insert(d);
                    *e = e.min(d);
                }
            }
            if points.len() > best.0 {
                best = (
                    points.len(),
                    points.values().sum::<f64>() / points.len() as f64,
                );
            }
        }
        best
    }

    /// Scores `pose` (focal length `focal_px`, working pixels) once the run has finished, by the code
    /// that verifies a refined candidate: G(P) and the SVM score of Eq. 1, the oriented edge
    /// coverages and the outline contrast from G(P)'s render, then the verification score. The
    /// inliers (the L of Eq. 1, and G(P)'s `f_corr` entries) are counted at the pose
    /// ([`Self::inliers_at`]), since a pose set by hand has no RANSAC behind it; every other term
    /// depends on the pose alone, so at a detection's pose they are the detection's own.
    pub fn score_pose(
        &mut self,
        pose: ModelToCamera,
        focal_px: f64,
    ) -> Result<PoseScore, SessionError> {
        self.check_finished()?;
        let (inliers, d_cost) = self.inliers_at(&pose, focal_px);
        let mut job = ScoreJob::new(Proposal { pose, focal_px }, inliers, d_cost, true);
        let candidate = loop {
            if let Some(c) = self.score_unit(&mut job)? {
                break c;
            }
        };
        let features = self
            .verification_features(&candidate)
            .ok_or_else(|| stage_err("teaching")(&"the pose has no coverages"))?;
        let score = self.verification_score(&candidate).unwrap_or(0.0);
        Ok(PoseScore {
            candidate,
            features,
            score,
        })
    }

    /// The terms of `pose` that one render of it gives, at once (the live score's first answer; the
    /// rest follow from [`Self::score_pose`]): the oriented edge coverages, the covered edge pixels
    /// and the projected size, the outline's colour evidence and the inliers. The entries of
    /// [`PENDING_TERMS`] (G(P) and the SVM score of Eq. 1) are 0 here.
    pub fn quick_pose_features(
        &mut self,
        pose: ModelToCamera,
        focal_px: f64,
    ) -> Result<QuickPoseScore, SessionError> {
        self.check_finished()?;
        let (inliers, d_cost) = self.inliers_at(&pose, focal_px);
        let proposal = Proposal { pose, focal_px };
        let coverages = self.coverages(&proposal, false, Of::Model)?;
        let contrast = self.pose_contrast_of(&proposal, Of::Model);
        let probe = ScoredCandidate {
            proposal,
            inliers,
            d_cost,
            features: Vec::new(),
            score: 0.0,
            refined: true,
            coverage: None,
            coverages: Some(coverages),
            contrast: Some(contrast),
        };
        let mut x = self
            .verification_features(&probe)
            .ok_or_else(|| stage_err("teaching")(&"the pose has no coverages"))?;
        for i in PENDING_TERMS {
            x[i] = 0.0;
        }
        Ok(QuickPoseScore {
            features: x,
            inliers,
        })
    }

    /// `pose` refined on the photo's edges as a candidate's refinement is (the session's
    /// iterations, the focal length refined too when it is not known), from the pose as it is: the
    /// "snap" of a pose set by hand. (The refinement's other starts, the pose moved 6 % along its
    /// ray and kept when the photo covers its edges better, are left out: from a hand-set pose that
    /// choice took a nearer, wrong pose in the test scene.) The start itself when it cannot be
    /// refined (no camera). On the model itself, a heavy one too: one refinement, not hundreds.
    pub fn snap_pose(
        &mut self,
        pose: ModelToCamera,
        focal_px: f64,
    ) -> Result<(ModelToCamera, f64), SessionError> {
        self.check_finished()?;
        let features = self
            .features
            .as_ref()
            .ok_or_else(|| stage_err("teaching")(&"no photo features"))?;
        let options = self.refine_options();
        let start = Proposal { pose, focal_px };
        Ok(
            match refine_pose(&mut self.renderer, &self.mesh, features, &start, &options) {
                Ok(out) => (out.candidate.pose, out.candidate.focal_px),
                Err(_) => (pose, focal_px),
            },
        )
    }

    /// The verified candidates (refined and verified, the set the end ranks), in the order they
    /// were verified, each with its verification features; the reported detections are among them
    /// ([`Self::reported`]).
    pub fn verified_candidates(&self) -> Vec<(usize, &ScoredCandidate, [f64; VERIFY_DIM])> {
        self.kept
            .iter()
            .chain(&self.turn_refine)
            .filter_map(|&i| {
                let c = self.scored.get(i)?;
                c.coverage?;
                Some((i, c, self.verification_features(c)?))
            })
            .collect()
    }

    /// The scored candidate behind reported detection `rank` (0 = the best), once finished.
    pub fn reported(&self, rank: usize) -> Option<&ScoredCandidate> {
        self.scored.get(*self.reported.get(rank)?)
    }

    /// The index into [`Self::scored`] of reported detection `rank`.
    pub fn reported_index(&self, rank: usize) -> Option<usize> {
        self.reported.get(rank).copied()
    }

    /// Eq. 9 between each candidate of the search, in the search's own order (RANSAC's, by inliers
    /// then D, before the screening refined or dropped any), and reported detection `rank`: the
    /// paper's Fig. 7 for this photo, with the detection standing for the truth. Empty before the end.
    pub fn search_errors(&self, rank: usize) -> Vec<f64> {
        let Some(d) = self.reported(rank) else {
            return Vec::new();
        };
        let vertices = self.mesh.positions();
        self.searched
            .iter()
            .map(|p| pose_error(vertices, &p.pose, &d.proposal.pose))
            .collect()
    }

    /// How many candidates the search found (all admissible, before the cut to
    /// [`SessionOptions::score_top`](super::SessionOptions::score_top)).
    pub fn searched_count(&self) -> usize {
        self.searched.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::scenes::fixture::{catalog_scene, scene_photo};
    use crate::session::SessionOptions;

    fn finished() -> Session {
        let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
        let options = SessionOptions {
            model_name: "lack.glb".into(),
            focal_px: Some(scene.object.focal_px),
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh, scene_photo(&scene), options).expect("session");
        s.run(|_| {}).expect("run");
        s
    }

    #[test]
    fn a_pose_is_scored_as_its_detection_was_and_worse_away_from_it() {
        let mut s = finished();
        let top = s.reported(0).expect("a detection").clone();
        let det = &s.result().expect("finished").detections[0];
        assert_eq!(
            det.pose, top.proposal.pose,
            "reported(0) is the top detection"
        );
        assert_eq!(det.score, top.coverage.expect("verified"));
        let at = s
            .score_pose(top.proposal.pose, top.proposal.focal_px)
            .expect("scored");
        let x = s.verification_features(&top).expect("features");
        // Every term but the inliers' (counted at the pose here, by RANSAC there) and the SVM
        // score that reads them is the detection's own.
        for (i, (a, b)) in at.features.iter().zip(&x).enumerate() {
            if i == 11 || i == 12 {
                continue;
            }
            assert_eq!(a, b, "term {i}: {a} at the pose, {b} in the detection");
        }
        // The quick answer has every term one render gives; G(P)'s and the SVM's are pending.
        let quick = s
            .quick_pose_features(top.proposal.pose, top.proposal.focal_px)
            .expect("quick");
        assert_eq!(quick.inliers, at.candidate.inliers);
        for (i, (q, a)) in quick.features.iter().zip(&at.features).enumerate() {
            if PENDING_TERMS.contains(&i) {
                assert_eq!(*q, 0.0, "term {i} is pending");
            } else {
                assert!((q - a).abs() < 0.02, "term {i}: quick {q}, full {a}");
            }
        }
        // The refined pose agrees with at least about as many correspondences as RANSAC's start.
        assert!(
            at.candidate.inliers + 5 >= top.inliers
                && at.candidate.inliers <= s.interest_points().len(),
            "inliers at the pose {} vs RANSAC's {}",
            at.candidate.inliers,
            top.inliers
        );
        // Turned 12° about the vertical: the outline leaves the photo's edges.
        let turn = crate::geometry::exp_so3(&crate::geometry::Vector3::new(0.0, 0.21, 0.0));
        let away = ModelToCamera {
            rotation: top.proposal.pose.rotation * turn,
            translation: top.proposal.pose.translation,
        };
        let off = s.score_pose(away, top.proposal.focal_px).expect("scored");
        assert!(
            off.features[0] < at.features[0] - 0.1 && off.score < at.score - 1.0,
            "coverage {} -> {}, score {} -> {}",
            at.features[0],
            off.features[0],
            at.score,
            off.score
        );
        // Snapping a pose turned 4.6° about the vertical brings it back to the detection. (Its capture
        // range is narrow: turned 4.6° and moved 5 mm sideways, it went to 0.087.)
        let vertices = s.mesh().positions().to_vec();
        let turn = crate::geometry::exp_so3(&crate::geometry::Vector3::new(0.0, 0.08, 0.0));
        let away = ModelToCamera {
            rotation: top.proposal.pose.rotation * turn,
            translation: top.proposal.pose.translation,
        };
        let (snapped, _) = s.snap_pose(away, top.proposal.focal_px).expect("snapped");
        let (e0, e1) = (
            pose_error(&vertices, &away, &top.proposal.pose),
            pose_error(&vertices, &snapped, &top.proposal.pose),
        );
        assert!(e1 < 0.5 * e0, "snap: Eq. 9 {e0:.4} -> {e1:.4}");
    }

    #[test]
    fn the_search_order_reaches_the_detection_and_the_verified_include_the_reported() {
        let s = finished();
        let errors = s.search_errors(0);
        assert_eq!(errors.len(), s.searched_count());
        assert!(errors.len() > 20, "{} candidates", errors.len());
        let first = errors
            .iter()
            .position(|&e| e < 0.1)
            .expect("one within 0.1");
        assert!(first < errors.len(), "first within 0.1 at {first}");
        let verified = s.verified_candidates();
        let top = s.reported_index(0).expect("a detection");
        assert!(verified.iter().any(|(i, _, _)| *i == top));
        // The verification weights over the features give each candidate its reported score.
        let w = s.weights().verify;
        for (_, c, x) in &verified {
            let score: f64 = x.iter().zip(&w).map(|(a, b)| a * b).sum();
            assert!((score - c.coverage.unwrap_or(f64::NAN)).abs() < 1e-9);
        }
    }

    #[test]
    fn teaching_questions_before_the_end_are_an_error_that_says_so() {
        let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
        let mut s =
            Session::new(mesh, scene_photo(&scene), SessionOptions::default()).expect("session");
        let e = s
            .score_pose(scene.object.pose, scene.object.focal_px)
            .expect_err("not finished");
        assert!(e.to_string().contains("has not finished"), "{e}");
        assert!(s.search_errors(0).is_empty());
        assert!(s.reported(0).is_none());
    }
}
