//! A first answer while the screening runs: once [`SessionOptions::early_after`] candidates are
//! screened, the best of them by the screening score is scored, refined from one start and
//! verified ([`Session::early_unit`]), so that a verified outline is on screen (the page's best so
//! far, [`Session::best_so_far`]) long before the screening, G(P) of its best and their refinement
//! are done. The final ranking never sees it: a run that finishes reports what it reported
//! without it; a run stopped early ([`Session::stop`]) keeps it beside whatever else was verified.

#[cfg(doc)]
use super::SessionOptions;
use super::scoring::ScoreJob;
use super::search::RawCandidate;
use super::{ScoredCandidate, Session, SessionError, stage_err};
use crate::score::refine::Refiner;

/// The default of [`SessionOptions::early_after`].
pub const EARLY_AFTER: usize = 16;

/// Where the first answer is.
#[derive(Default)]
#[allow(
    clippy::large_enum_variant,
    reason = "one per session, moved once per unit of the first answer"
)]
pub(super) enum Early {
    /// Not begun.
    #[default]
    Waiting,
    /// G(P) and the SVM score of the chosen candidate, before its refinement.
    Scoring(ScoreJob),
    /// Its refinement (one start), the candidate as scored beside it.
    Refining(Box<Refiner>, ScoredCandidate),
    /// The verification of its refined pose.
    Verifying(ScoreJob, ScoredCandidate),
    /// Verified (`None`: nothing could be verified).
    Done(Option<ScoredCandidate>),
}

impl Session {
    /// Whether the first answer is due before screening candidate `i`: after
    /// [`SessionOptions::early_after`] candidates, without a given start (whose refinement is the
    /// answer asked for).
    pub(super) fn early_due(&self, i: usize) -> bool {
        let after = self.options.early_after;
        after > 0
            && i == after.min(self.raw.len())
            && matches!(self.early, Early::Waiting)
            && self.options.initial.is_none()
    }

    /// One unit of the first answer over the `screened` candidates screened so far: true once it is
    /// verified (or cannot be). As in the refinement proper, a heavy model's stand-in is scored
    /// and refined and the model itself verifies (its [`ScoreJob`] of a refined pose).
    pub(super) fn early_unit(&mut self, screened: usize) -> Result<bool, SessionError> {
        self.early = match std::mem::take(&mut self.early) {
            Early::Waiting => {
                let best = (0..screened.min(self.screen.len()))
                    .map(|j| (j, self.screening_score(j)))
                    .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
                match best {
                    Some((j, _)) => {
                        let RawCandidate {
                            proposal,
                            inliers,
                            d_cost,
                        } = self.raw[j];
                        let evidence = self.screen[j];
                        Early::Scoring(ScoreJob {
                            coverages: Some(evidence.coverages),
                            contrast: Some(evidence.contrast),
                            ..ScoreJob::new(proposal, inliers, d_cost, false)
                        })
                    }
                    None => Early::Done(None),
                }
            }
            Early::Scoring(mut job) => match self.score_unit(&mut job)? {
                Some(scored) => {
                    let features = self
                        .features
                        .as_ref()
                        .ok_or_else(|| stage_err("scoring")(&"no photo features"))?;
                    let options = self.refine_options();
                    match Refiner::new(&self.rendered, features, &scored.proposal, &options) {
                        Ok(r) => Early::Refining(Box::new(r), scored),
                        Err(_) => Early::Done(None),
                    }
                }
                None => Early::Scoring(job),
            },
            Early::Refining(mut refiner, scored) => {
                let features = self
                    .features
                    .as_ref()
                    .ok_or_else(|| stage_err("scoring")(&"no photo features"))?;
                if !refiner
                    .step(&mut self.renderer, &self.rendered, features)
                    .unwrap_or(true)
                {
                    Early::Refining(refiner, scored)
                } else {
                    let out = refiner.finish(&mut self.renderer, &self.rendered, features);
                    let pose = if self.admissible(&out.candidate) {
                        out.candidate
                    } else {
                        scored.proposal
                    };
                    let job = ScoreJob::new(pose, scored.inliers, scored.d_cost, true);
                    Early::Verifying(job, scored)
                }
            }
            Early::Verifying(mut job, start) => match self.score_unit(&mut job)? {
                Some(v) => {
                    // As the refinement proper: the start is kept when it verifies better.
                    let v = self.verified_against(start, v);
                    Early::Done(v.coverage.is_some().then_some(v))
                }
                None => Early::Verifying(job, start),
            },
            done @ Early::Done(_) => done,
        };
        Ok(matches!(self.early, Early::Done(_)))
    }

    /// The first answer, once verified.
    pub fn early_answer(&self) -> Option<&ScoredCandidate> {
        match &self.early {
            Early::Done(c) => c.as_ref(),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::eval::scenes::fixture::{catalog_scene, scene_photo};
    use crate::eval::symmetry::{detect_symmetry, symmetric_pose_error};
    use crate::session::{SessionOptions, Stage, Units};

    use super::*;

    fn session(early_after: usize) -> (Session, crate::geometry::camera::ModelToCamera) {
        let (mesh, scene) = catalog_scene("lack", 11, 0).expect("scene");
        let options = SessionOptions {
            model_name: "lack.glb".into(),
            focal_px: Some(scene.object.focal_px),
            early_after,
            ..SessionOptions::default()
        };
        let truth = scene.object.pose;
        (
            Session::new(mesh, scene_photo(&scene), options).expect("session"),
            truth,
        )
    }

    /// The first answer is verified during the screening, near the truth on this clean scene,
    /// shown as the best so far; the finished run reports exactly what a run without it reports;
    /// a run stopped then keeps it.
    #[test]
    fn the_first_answer_comes_during_the_screening_and_changes_no_result() {
        let (mut s, truth) = session(EARLY_AFTER);
        while s.early_answer().is_none() && s.stage() != Stage::Done {
            assert!(s.best_so_far().is_none(), "nothing verified before it");
            s.step(&mut Units(1)).expect("step");
        }
        assert_eq!(
            s.stage(),
            Stage::Scoring,
            "verified while the screening runs"
        );
        assert!(s.scored().is_empty(), "before G(P) of the screened best");
        let early = s.early_answer().expect("a first answer").clone();
        assert!(early.coverage.is_some(), "verified");
        let symmetry = detect_symmetry(s.mesh());
        let error = symmetric_pose_error(
            s.mesh().positions(),
            &symmetry,
            &early.proposal.pose,
            &truth,
        );
        assert!(error < 0.1, "symmetric Eq. 9 of the first answer {error}");
        assert_eq!(
            s.best_so_far().map(|c| c.proposal.pose),
            Some(early.proposal.pose)
        );

        let kept = s.stop().expect("kept").clone();
        assert!(kept.stopped);
        assert_eq!(kept.detections.len(), 1);
        assert_eq!(kept.detections[0].pose, early.proposal.pose);

        let (mut s, _) = session(EARLY_AFTER);
        let with = s.run(|_| {}).expect("run").clone();
        assert!(s.early_answer().is_some());
        let (mut plain, _) = session(0);
        let without = plain.run(|_| {}).expect("run").clone();
        assert!(plain.early_answer().is_none());
        assert_eq!(with.detections, without.detections);
    }
}
