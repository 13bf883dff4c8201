//! Stage 7, refinement and verification: each candidate kept after NMS refined on the photo's
//! edges from [`REFINE_DEPTH_STARTS`] ([`Session::refine_unit`]), verified at its refined pose
//! (the start kept when it verifies better), and whether the answer is already clear enough to
//! stop ([`Session::answer_is_clear`]).

#[cfg(doc)]
use super::SessionOptions;
use super::scoring::ScoreJob;
use super::weights::COVERAGE_RADII_PX;
use super::{ScoredCandidate, Session, SessionError, stage_err};
use crate::score::refine::{Refiner, oriented_coverages};
use crate::score::{NmsOptions, RefineOptions};

/// The default of [`SessionOptions::stop_confidence`](super::SessionOptions::stop_confidence):
/// the calibrated confidence of the best verified detection at which the rest of the refinement
/// and the turns are skipped.
pub const STOP_CONFIDENCE: f64 = 0.9;

/// The starts of a candidate's refinement: its translation scaled by these factors (the model moved
/// along the ray through its origin: the same place in the image, 6 % nearer or farther). ICP on
/// edges converges to the true pose from a start on one side of it in depth and stalls from the
/// other (a start too near lays its outline over the background's edges); of the three refined
/// poses the one whose edges the photo covers best is kept. From nudged true poses of the 36 clean
/// validation scenes (rotation ~6°, depth ±8 %, `examples/refine_conv.rs`, FP_NUDGE=2): Eq. 9 below
/// 0.01 after refinement for 47 of 144 with one start, 72 with these three (58 with one start and
/// 30 iterations instead of 10).
pub const REFINE_DEPTH_STARTS: [f64; 3] = [1.0, 1.06, 0.94];

impl Session {
    /// The candidates refined in the refinement proper (before the turns).
    pub(super) fn refinements(&self) -> usize {
        self.kept.len().min(self.options.refine_top)
    }

    /// One unit of the refinement of candidate `index`: the start (its cost), one iteration of
    /// [`Refiner`], the end (the best iterate), then the units of its verification (scoring the
    /// refined pose, [`Session::score_unit`]); true when it is done.
    pub(super) fn refine_unit(
        &mut self,
        index: usize,
        position: usize,
    ) -> Result<bool, SessionError> {
        let Some(start) = self.scored.get(index).cloned() else {
            return Ok(true);
        };
        if let Some(mut job) = self.job.take() {
            return match self.score_unit(&mut job)? {
                Some(s) => {
                    self.verified(index, s);
                    Ok(true)
                }
                None => {
                    self.job = Some(job);
                    Ok(false)
                }
            };
        }
        // The user's start is theirs to judge: only RANSAC's candidates must look plausible. It is
        // refined on the plain map (image unit 10).
        let given = index == 0 && self.options.initial.is_some();
        let features = if given {
            self.plain_features.as_ref()
        } else {
            self.features.as_ref()
        };
        let features = features.ok_or_else(|| {
            stage_err("refinement")(&if given {
                "no plain-map features"
            } else {
                "no photo features"
            })
        })?;
        let Some(refiner) = self.refiner.as_mut() else {
            let options = self.refine_options();
            let mut from = start.proposal;
            from.pose.translation *= REFINE_DEPTH_STARTS
                .get(self.refine_start)
                .copied()
                .unwrap_or(1.0);
            self.refiner = Refiner::new(&self.rendered, features, &from, &options).ok();
            if self.refiner.is_none() {
                // The start cannot be refined (no camera): verified as it is.
                self.refine_start = 0;
                self.refine_best = None;
                self.job = Some(ScoreJob::new(
                    start.proposal,
                    start.inliers,
                    start.d_cost,
                    true,
                ));
            }
            return Ok(false);
        };
        let finished = refiner
            .step(&mut self.renderer, &self.rendered, features)
            .unwrap_or(true);
        if !finished {
            return Ok(false);
        }
        let Some(refiner) = self.refiner.take() else {
            return Ok(true);
        };
        let out = refiner.finish(&mut self.renderer, &self.rendered, features);
        // With f estimated every refined candidate gets the starts (the first 8 only: 15 → 13 of 90).
        let top = if self.known_focal().is_some() {
            self.options.refine_starts_top
        } else {
            usize::MAX
        };
        let starts = if position < top {
            self.options
                .refine_starts
                .clamp(1, REFINE_DEPTH_STARTS.len())
        } else {
            1
        };
        if given || self.admissible(&out.candidate) {
            // One start leaves nothing to choose between: no render for its coverage.
            let coverage = if starts > 1 {
                oriented_coverages(
                    &mut self.renderer,
                    &self.rendered,
                    features,
                    &out.candidate,
                    &COVERAGE_RADII_PX[..1],
                )
                .and_then(|c| c.first().copied())
                .unwrap_or(0.0)
            } else {
                0.0
            };
            if self.refine_best.is_none_or(|(best, _)| coverage > best) {
                self.refine_best = Some((coverage, out.candidate));
            }
        }
        self.refine_start += 1;
        if self.refine_start < starts {
            return Ok(false);
        }
        self.refine_start = 0;
        if given {
            // Only the given start reads the plain map's features.
            self.plain_features = None;
        }
        let refined = self.refine_best.take().map_or(start.proposal, |(_, p)| p);
        self.job = Some(ScoreJob::new(refined, start.inliers, start.d_cost, true));
        Ok(false)
    }

    /// The options of a candidate's refinement ([`SessionOptions::refine_iterations`] and
    /// [`SessionOptions::refine_coarse`], the focal length free when it is estimated).
    pub(super) fn refine_options(&self) -> RefineOptions {
        RefineOptions {
            refine_focal: self.known_focal().is_none(),
            max_iterations: self.options.refine_iterations,
            coarse_iterations: self.options.refine_coarse,
            ..RefineOptions::default()
        }
    }

    /// Candidate `index` verified as `s` (scored at its refined pose, [`Session::refine_unit`]):
    /// sets its coverage (the reported score).
    fn verified(&mut self, index: usize, s: ScoredCandidate) {
        let Some(start) = self.scored.get(index).cloned() else {
            return;
        };
        self.scored[index] = self.verified_against(start, s);
    }

    /// `refined` (scored at the refined pose of `start`) with its verification score; the start
    /// (its coverages measured at scoring) instead when it is not verified yet and verifies
    /// better: refinement must not lower the verification score.
    pub(super) fn verified_against(
        &self,
        start: ScoredCandidate,
        mut refined: ScoredCandidate,
    ) -> ScoredCandidate {
        refined.coverage = self.verification_score(&refined);
        if let (Some(before), Some(after)) = (self.verification_score(&start), refined.coverage)
            && start.coverage.is_none()
            && before > after
        {
            return ScoredCandidate {
                coverage: Some(before),
                ..start
            };
        }
        refined
    }

    /// Whether the run may end after `refined` refinements ([`SessionOptions::stop_confidence`]):
    /// the confidence the end would report for the best of the verified so far (after their
    /// NMS), against the best other.
    pub(super) fn answer_is_clear(&self, refined: usize) -> bool {
        let Some(threshold) = self.options.stop_confidence else {
            return false;
        };
        if refined < self.options.stop_after.max(1) || self.options.initial.is_some() {
            return false;
        }
        let verified: Vec<usize> = self.kept[..refined.min(self.kept.len())]
            .iter()
            .copied()
            .filter(|&i| self.scored[i].coverage.is_some())
            .collect();
        let order = self.suppress_by(
            &verified,
            |s| s.coverage.unwrap_or(0.0),
            &NmsOptions::default(),
        );
        let scores: Vec<f64> = order
            .iter()
            .take(2)
            .map(|&i| self.scored[i].coverage.unwrap_or(0.0))
            .collect();
        self.calibration
            .confidences(&scores)
            .first()
            .is_some_and(|&c| c >= threshold)
    }
}
