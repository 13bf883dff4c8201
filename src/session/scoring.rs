//! Stage 6 after the screening: G(P) and the SVM score of Eq. 1 in parts ([`Session::score_unit`],
//! also the verification of a refined pose), the edge coverages of a pose
//! ([`Session::coverages`]) and non-maximum suppression ([`Session::suppress`]).

use super::weights::{COVERAGE_RADII_PX, coverage_entries};
use super::{ScoredCandidate, Session, SessionError, stage_err};
use crate::model::mesh::Mesh;
#[cfg(doc)]
use crate::score::GlobalScorer;
use crate::score::contrast::{CONTRAST_DIM, outline_contrast};
use crate::score::refine::{oriented_coverage_counts, render_coverage_counts};
use crate::score::{NmsOptions, Proposal, non_maximum_suppression};

/// A candidate scored in parts: G(P) through [`GlobalScorer::begin`] and [`GlobalScorer::resume`] (a
/// part per unit), then the SVM score and the coverages (one unit).
pub(super) struct ScoreJob {
    pub(super) proposal: Proposal,
    pub(super) inliers: usize,
    pub(super) d_cost: f64,
    /// A verification (of a refined pose, or of a pose set by hand): scored on the model itself,
    /// not on a heavy model's stand-in ([`Of`]).
    pub(super) refined: bool,
    pub(super) started: bool,
    pub(super) features: Option<[f64; crate::score::FEATURE_DIM]>,
    /// The pose's coverages and outline contrast when the screening measured them already.
    pub(super) coverages: Option<[f64; 5]>,
    pub(super) contrast: Option<[f64; CONTRAST_DIM]>,
}

/// What a render of the session is of. The stand-in of a heavy model (the session's `rendered`
/// mesh, the model itself for a light one) is what the pipeline searches, screens, scores and
/// refines with; the model itself is what verifies (the reported scores, the teaching panel's
/// terms) and what the reported boxes are measured on. The stand-in's outline and edges lie within
/// a pixel of the model's (`render::stand_in`'s check); refining on the model instead cost a
/// 100 000-triangle model 1.5 s more per run and found as many correct tops on the heavy
/// validation meshes (54 of 96 scene runs either way; a polish of 3 iterations on the model after
/// the stand-in's refinement: 54 too; docs/history/PERFORMANCE-log.md, session 19).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Of {
    /// The mesh the pipeline renders.
    StandIn,
    /// The model as given.
    Model,
}

impl Of {
    /// What `job` renders: the model for a verification, else the stand-in.
    pub(super) fn of_job(job: &ScoreJob) -> Self {
        if job.refined { Of::Model } else { Of::StandIn }
    }

    /// The mesh of `self` among the session's `stand_in` (its rendered mesh) and `model`.
    pub(super) fn pick<'a>(self, stand_in: &'a Mesh, model: &'a Mesh) -> &'a Mesh {
        match self {
            Of::StandIn => stand_in,
            Of::Model => model,
        }
    }
}

impl ScoreJob {
    pub(super) fn new(proposal: Proposal, inliers: usize, d_cost: f64, refined: bool) -> Self {
        Self {
            proposal,
            inliers,
            d_cost,
            refined,
            started: false,
            features: None,
            coverages: None,
            contrast: None,
        }
    }
}

/// Before refinement, NMS suppresses a candidate by box overlap only once this many kept ones overlap
/// it ([`NmsOptions::max_overlapping`]): several poses per image region reach refinement, so a wrong
/// pose scored first cannot remove the right one before verification (known-f sym AP@0.1 on the
/// second validation batch 0.25 → 0.48 with 2, the same with 3; session 6, on the 36 clean
/// validation scenes: a correct refined candidate in 19 with 2, 21 with 4, the same with 8, where
/// the pose NMS binds).
const PRE_NMS_OVERLAPPING: usize = 4;

impl Session {
    /// One unit of scoring `job`: the render of G(P), a part of G(P), or (last) the SVM score of
    /// Eq. 1 and the coverages; the scored candidate after the last.
    pub(super) fn score_unit(
        &mut self,
        job: &mut ScoreJob,
    ) -> Result<Option<ScoredCandidate>, SessionError> {
        let e = stage_err("scoring");
        let features = self
            .features
            .as_ref()
            .ok_or_else(|| e(&"no photo features"))?;
        if !job.started {
            job.started = true;
            let mesh = Of::of_job(job).pick(&self.rendered, &self.mesh);
            job.features = self
                .scorer
                .begin(mesh, features, &job.proposal, job.inliers as u32)
                .map_err(|x| e(&x))?;
            return Ok(None);
        }
        let Some(x) = job.features else {
            job.features = self.scorer.resume(features).map_err(|x| e(&x))?;
            return Ok(None);
        };
        let score = self.svm.score(&x).map_err(|x| e(&x))?;
        let of = Of::of_job(job);
        let coverages = Some(match job.coverages {
            Some(c) => c,
            None => self.coverages(&job.proposal, true, of)?,
        });
        let (w, h) = self.size();
        let contrast = Some(
            match (job.contrast, self.scorer.render_at(&job.proposal, w, h)) {
                (Some(k), _) => k,
                (None, Some(render)) => outline_contrast(
                    &self.photo.rgb,
                    &self.colour_bins,
                    &render.mask(),
                    render.origin,
                ),
                (None, None) => self.pose_contrast_of(&job.proposal, of),
            },
        );
        Ok(Some(ScoredCandidate {
            proposal: job.proposal,
            inliers: job.inliers,
            d_cost: job.d_cost,
            features: x.to_vec(),
            score,
            refined: job.refined,
            coverage: None,
            coverages,
            contrast,
        }))
    }

    /// Non-maximum suppression over `indices` of the scored candidates by `key` (higher first).
    pub(super) fn suppress_by(
        &self,
        indices: &[usize],
        key: impl Fn(&ScoredCandidate) -> f64,
        options: &NmsOptions,
    ) -> Vec<usize> {
        let items: Vec<crate::score::nms::Scored> = indices
            .iter()
            .map(|&i| {
                let s = &self.scored[i];
                crate::score::nms::Scored {
                    candidate: s.proposal,
                    score: key(s),
                    bbox: self.nms_box(s),
                }
            })
            .collect();
        non_maximum_suppression(&items, self.pose_points(), options)
            .into_iter()
            .map(|k| indices[k])
            .collect()
    }

    /// The box the NMS compares of candidate `s`: its model's projected box in the working photo
    /// (none: the empty box).
    pub(super) fn nms_box(&self, s: &ScoredCandidate) -> [f64; 4] {
        let (w, h) = self.size();
        s.proposal
            .projected_box(&self.rendered, w, h)
            .unwrap_or([0.0; 4])
    }

    /// NMS by the SVM score (poses and boxes, [`NmsOptions::default`]) before refinement. (Merging
    /// only near-duplicate poses here, so that a wrong pose over the same region could not suppress
    /// the correct one before verification, was tried: known-f AP rose slightly, unknown-f AP fell
    /// from 0.15 to 0.07 on 36 validation scenes; docs/history/RESULTS-log.md.)
    pub(super) fn suppress(&mut self) -> Vec<usize> {
        let all: Vec<usize> = (0..self.scored.len()).collect();
        let options = NmsOptions {
            max_overlapping: PRE_NMS_OVERLAPPING,
            ..NmsOptions::default()
        };
        let mut kept = self.suppress_by(&all, |s| self.preselection_score(s), &options);
        if self.options.initial.is_some() && !self.scored.is_empty() {
            // The given start (scored first) is refined first, whatever its score.
            kept.retain(|&i| i != 0);
            kept.insert(0, 0);
        }
        kept
    }

    /// The edge evidence of `pose` ([`ScoredCandidate::coverages`]; zeros when nothing renders),
    /// from the render G(P) just made of it when `after_g` and there is one, else from its own render.
    pub(super) fn coverages(
        &mut self,
        pose: &Proposal,
        after_g: bool,
        of: Of,
    ) -> Result<[f64; 5], SessionError> {
        let mesh = of.pick(&self.rendered, &self.mesh);
        let (w, h) = self.size();
        let features = self
            .features
            .as_ref()
            .ok_or_else(|| stage_err("scoring")(&"no photo features"))?;
        let counts = match self.scorer.render_at(pose, w, h).filter(|_| after_g) {
            Some(render) => render_coverage_counts(render, features, &COVERAGE_RADII_PX),
            None => oriented_coverage_counts(
                &mut self.renderer,
                mesh,
                features,
                pose,
                &COVERAGE_RADII_PX,
            ),
        };
        Ok(coverage_entries(mesh, pose, counts.as_ref(), w, h))
    }
}
