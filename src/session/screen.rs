//! The screening cascade of stage 6: every ranked candidate gets a few quick refinement iterations
//! and its edge and colour evidence ([`Session::screen_unit`]), and only the best by the screening
//! score ([`LearntWeights::screen`]) go on to G(P) ([`Session::screen_candidates`]). The turns are
//! screened the same way ([`Session::screen_pose`]).

use super::scoring::Of;
use super::search::RawCandidate;
use super::weights::{COVERAGE_RADII_PX, coverage_entries};
#[cfg(doc)]
use super::{LearntWeights, SessionOptions};
use super::{ScoredCandidate, Session, SessionError, stage_err};
use crate::score::contrast::{CONTRAST_DIM, pose_contrast};
use crate::score::refine::Refiner;
use crate::score::{Proposal, RefineOptions};

/// The evidence the screening measures of a pose ([`ScoredCandidate::coverages`] and
/// [`ScoredCandidate::contrast`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct ScreenEvidence {
    /// Oriented edge coverage at 1.5, 3 and 5 px, the rendered edge pixels, the projected box
    /// diagonal ([`coverage_entries`]).
    pub(super) coverages: [f64; 5],
    /// The outline's colour contrast ([`pose_contrast`]).
    pub(super) contrast: [f64; CONTRAST_DIM],
}

/// A screened pose: the one kept (the start or its quick refinement's end) and its evidence.
#[derive(Debug, Clone, Copy)]
pub(super) struct Screened {
    pub(super) pose: Proposal,
    pub(super) evidence: ScreenEvidence,
}

/// One unit of a screening refinement: its end, its probe's iterate to judge, or more to come.
enum Step {
    Done(crate::score::refine::QuickRefine),
    Probed(Box<Refiner>, Proposal, Option<(Vec<usize>, usize)>),
    Going,
}

/// The default of [`SessionOptions::screen_iterations`]. Correct tops over the 216 validation
/// scenes with f known (`scripts/eval-batches.sh`, RANSAC seeds 1 / 2): 0 iterations 100 / 103, 2
/// 112, 4 119 / 116, 6 122 / 120, 8 122; f estimated, 0 → 6: 33 → 49 (seed 1). Native time per image
/// with f known 1.37 → 2.53 s (docs/history/RESULTS-log.md, session 8).
pub const SCREEN_ITERATIONS: u32 = 6;

impl Session {
    /// The screening score of `raw[i]`: [`LearntWeights::screen`] over the features known before
    /// G(P).
    pub(super) fn screening_score(&self, i: usize) -> f64 {
        let RawCandidate {
            proposal, inliers, ..
        } = self.raw[i];
        self.screening_score_of(proposal, inliers, self.screen.get(i).copied())
    }

    /// [`Self::screening_score`] of a pose with `inliers` and its coverages.
    pub(super) fn screening_score_of(
        &self,
        proposal: Proposal,
        inliers: usize,
        evidence: Option<ScreenEvidence>,
    ) -> f64 {
        let coverages = evidence.map(|e| e.coverages);
        let contrast = evidence.map(|e| e.contrast);
        let probe = ScoredCandidate {
            proposal,
            inliers,
            d_cost: 0.0,
            features: Vec::new(),
            score: 0.0,
            refined: false,
            coverage: None,
            coverages,
            contrast,
        };
        self.weighted(&probe, &self.learnt.screen)
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// Screens `raw[i]`: [`SessionOptions::screen_iterations`] of refinement ([`quick_refine`](crate::score::refine::quick_refine)),
    /// the refined pose replacing the candidate when it is admissible and screens better, and the
    /// coverages and outline contrast of the pose kept (the end's from the render that measured its
    /// coverage, the start's from the first iteration's). A unit per refinement iteration, the
    /// last also rendering the end for its evidence and making the choice: no unit holds more than
    /// two renders (the whole refinement in one unit took up to 58 ms in wasm); `None` until the
    /// last. A given start (always kept)
    /// is measured as it is: its refinement is on the plain map ([`Self::image_unit`] 10).
    pub(super) fn screen_unit(&mut self, i: usize) -> Result<Option<ScreenEvidence>, SessionError> {
        let RawCandidate {
            proposal: pose,
            inliers,
            ..
        } = self.raw[i];
        if i == 0 && self.options.initial.is_some() {
            let coverages = self.coverages(&pose, false, Of::StandIn)?;
            return Ok(Some(ScreenEvidence {
                coverages,
                contrast: self.pose_contrast(&pose),
            }));
        }
        Ok(self.screen_pose(pose, inliers, true)?.map(|s| {
            self.raw[i].proposal = s.pose;
            s.evidence
        }))
    }

    /// [`Self::screen_unit`] of any pose with `inliers`: the pose kept (the start or the refined
    /// end) and its evidence, `None` until its last unit. The start's contrast is taken from the
    /// first iteration's render (made at the start over its window), the end's from the render
    /// that measures the end's coverage: no render of its own.
    pub(super) fn screen_pose(
        &mut self,
        pose: Proposal,
        inliers: usize,
        probe: bool,
    ) -> Result<Option<Screened>, SessionError> {
        if self.options.screen_iterations == 0 {
            let coverages = self.coverages(&pose, false, Of::StandIn)?;
            let evidence = ScreenEvidence {
                coverages,
                contrast: self.pose_contrast(&pose),
            };
            return Ok(Some(Screened { pose, evidence }));
        }
        let features = self
            .features
            .as_ref()
            .ok_or_else(|| stage_err("scoring")(&"no photo features"))?;
        let refiner = match self.screener.take() {
            Some(r) => Ok(r),
            None => {
                self.screen_start_contrast = None;
                let options = RefineOptions {
                    refine_focal: self.known_focal().is_none(),
                    max_iterations: self.options.screen_iterations,
                    coarse_iterations: self.options.screen_coarse,
                    ..RefineOptions::default()
                };
                let probe_at = self.options.screen_probe_at;
                Refiner::quick(
                    &self.rendered,
                    features,
                    &pose,
                    &options,
                    &COVERAGE_RADII_PX,
                )
                .map(|r| {
                    if probe && probe_at > 0 {
                        r.probe_at(probe_at)
                    } else {
                        r
                    }
                })
            }
        };
        // One refinement iteration per unit; the refinement's end is judged in the unit of its
        // last iteration.
        let q = refiner.and_then(|mut r| {
            let done = r.step(&mut self.renderer, &self.rendered, features)? || r.is_spent();
            if !done && let Some((mid, counts)) = r.take_probe() {
                return Ok(Step::Probed(Box::new(r), mid, counts));
            }
            if r.iterations() == 1 {
                // The renderer's last render is the first iteration's, of the start (when the
                // first iteration rendered at all: `pose_contrast` checks).
                self.screen_start_contrast = Some(pose_contrast(
                    &mut self.renderer,
                    &self.rendered,
                    &self.photo.rgb,
                    &self.colour_bins,
                    &pose,
                ));
            }
            if done {
                return Ok(Step::Done(r.finish_quick(
                    &mut self.renderer,
                    &self.rendered,
                    features,
                )));
            }
            self.screener = Some(r);
            Ok(Step::Going)
        });
        let q = match q {
            Ok(Step::Done(q)) => Ok(Some(q)),
            Ok(Step::Going) => Ok(None),
            Ok(Step::Probed(r, mid, counts)) => {
                if self.hopeless(mid, inliers, counts.as_ref()) {
                    Ok(Some(r.finish_quick_at(mid, counts)))
                } else {
                    self.screener = Some(*r);
                    Ok(None)
                }
            }
            Err(e) => Err(e),
        };
        let start_contrast = |s: &mut Self| match s.screen_start_contrast.take() {
            Some(k) => k,
            None => s.pose_contrast(&pose),
        };
        let q = match q {
            Ok(Some(q)) => q,
            Ok(None) => return Ok(None),
            Err(_) => {
                let coverages = self.coverages(&pose, false, Of::StandIn)?;
                let evidence = ScreenEvidence {
                    coverages,
                    contrast: start_contrast(self),
                };
                return Ok(Some(Screened { pose, evidence }));
            }
        };
        let (w, h) = self.size();
        let start = ScreenEvidence {
            coverages: coverage_entries(&self.rendered, &pose, q.start_counts.as_ref(), w, h),
            contrast: start_contrast(self),
        };
        if q.end == pose || !self.admissible(&q.end) {
            return Ok(Some(Screened {
                pose,
                evidence: start,
            }));
        }
        // The end's render is the renderer's last.
        let end = ScreenEvidence {
            coverages: coverage_entries(&self.rendered, &q.end, q.end_counts.as_ref(), w, h),
            contrast: self.pose_contrast(&q.end),
        };
        if self.screening_score_of(q.end, inliers, Some(end))
            > self.screening_score_of(pose, inliers, Some(start))
        {
            return Ok(Some(Screened {
                pose: q.end,
                evidence: end,
            }));
        }
        Ok(Some(Screened {
            pose,
            evidence: start,
        }))
    }

    /// Whether a screened candidate whose refinement reached `mid` at its probe
    /// ([`SessionOptions::screen_probe_at`]), the coverage `counts` measured there, is past hope:
    /// its screening score there (the outline contrast from the probe's render, no render of its
    /// own) plus [`SessionOptions::screen_probe_margin`] below the bar of the screening so far, the
    /// [`SessionOptions::full_top`]-th best screening score of the candidates screened before it
    /// (none until that many are).
    fn hopeless(
        &mut self,
        mid: Proposal,
        inliers: usize,
        counts: Option<&(Vec<usize>, usize)>,
    ) -> bool {
        let bar = self.screen_bar();
        if !bar.is_finite() {
            return false;
        }
        let (w, h) = self.size();
        let evidence = ScreenEvidence {
            coverages: coverage_entries(&self.rendered, &mid, counts, w, h),
            contrast: self.pose_contrast(&mid),
        };
        let score = self.screening_score_of(mid, inliers, Some(evidence));
        score + self.options.screen_probe_margin < bar
    }

    /// The [`SessionOptions::full_top`]-th best screening score of the candidates screened so far
    /// (a given start aside); minus infinity while fewer are.
    fn screen_bar(&self) -> f64 {
        let given = usize::from(self.options.initial.is_some());
        let k = self.options.full_top.saturating_sub(given);
        let mut scores: Vec<f64> = (given..self.screen.len())
            .map(|j| self.screening_score(j))
            .collect();
        if k == 0 || scores.len() < k {
            return f64::NEG_INFINITY;
        }
        scores.sort_by(|a, b| b.total_cmp(a));
        scores[k - 1]
    }

    /// The outline contrast of `pose` ([`pose_contrast`]: the renderer's last render when it was
    /// made at `pose` over its window).
    pub(super) fn pose_contrast(&mut self, pose: &Proposal) -> [f64; CONTRAST_DIM] {
        self.pose_contrast_of(pose, Of::StandIn)
    }

    /// [`Self::pose_contrast`] of a render of the stand-in or of the model.
    pub(super) fn pose_contrast_of(&mut self, pose: &Proposal, of: Of) -> [f64; CONTRAST_DIM] {
        let mesh = of.pick(&self.rendered, &self.mesh);
        pose_contrast(
            &mut self.renderer,
            mesh,
            &self.photo.rgb,
            &self.colour_bins,
            pose,
        )
    }

    /// Keeps the [`SessionOptions::full_top`] candidates best by the screening score (a given start
    /// always), in their (inliers, D) order.
    pub(super) fn screen_candidates(&mut self) {
        self.screened = self.raw.len();
        let given = usize::from(self.options.initial.is_some());
        let mut order: Vec<(usize, f64)> = (given..self.raw.len())
            .map(|i| (i, self.screening_score(i)))
            .collect();

        order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        order.truncate(self.options.full_top.saturating_sub(given));
        let mut keep: Vec<usize> = (0..given)
            .chain(order.into_iter().map(|(i, _)| i))
            .collect();
        keep.sort_unstable();
        self.raw = keep.iter().map(|&i| self.raw[i]).collect();
        self.screen = keep.iter().map(|&i| self.screen[i]).collect();
    }
}
