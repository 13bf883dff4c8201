//! The turns, after the refinement: the best verified poses turned about the model's vertical axis
//! where they stand ([`Session::turned`]), screened, and the best of each parent chosen for
//! refinement and verification ([`Session::choose_turns`]).

#[cfg(doc)]
use super::SessionOptions;
use super::{ScoredCandidate, Session};
#[cfg(doc)]
use crate::geometry::camera::ModelToCamera;
use crate::score::Proposal;

/// A turned pose of a verified parent: the pose (after its screening, the pose the screening
/// kept), the parent's inliers and D, and the parent's index in [`Session::scored`].
#[derive(Debug, Clone, Copy)]
pub(super) struct Turn {
    pub(super) proposal: Proposal,
    pub(super) inliers: usize,
    pub(super) d_cost: f64,
    pub(super) parent: usize,
}

/// Positions of a turn about the model's vertical axis ([`Session::turned`]): the parent and
/// TURN_STEPS − 1 turns, 30° apart.
pub(super) const TURN_STEPS: usize = 12;

impl Session {
    /// The turns' work in refined candidates, for [`Session::progress`]: per parent, the screening
    /// of its turns and the turns refined.
    pub(super) fn turn_work(&self) -> usize {
        self.options.turn_parents.min(self.refinements())
            * (1 + self.options.turn_keep.min(TURN_STEPS - 1))
    }

    /// The parents' turned poses: the first [`SessionOptions::turn_parents`] verified candidates
    /// by their verification score (no NMS: two poses of the object's place that differ in more
    /// than the turn are both worth turning; with the final NMS the same 216 validation scenes gave
    /// 138 correct tops against 139), each turned by k · 360° / [`TURN_STEPS`] (k = 1, …, TURN_STEPS − 1)
    /// about the model's vertical axis (glTF +Y) through its box centre
    /// ([`ModelToCamera::turned_about_vertical`]: upright and where it was in the photo), the
    /// admissible ones.
    pub(super) fn turned(&self) -> Vec<Turn> {
        if self.options.turn_keep == 0 {
            return Vec::new();
        }
        let mut parents: Vec<usize> = self
            .kept
            .iter()
            .copied()
            .filter(|&i| self.scored[i].coverage.is_some())
            .collect();
        parents.sort_by(|&a, &b| {
            self.scored[b]
                .coverage
                .unwrap_or(0.0)
                .total_cmp(&self.scored[a].coverage.unwrap_or(0.0))
                .then(a.cmp(&b))
        });
        let centre = self.rendered.bounds().centre();
        let mut turns = Vec::new();
        for &i in parents.iter().take(self.options.turn_parents) {
            let c = &self.scored[i];
            for k in 1..TURN_STEPS {
                let angle = std::f64::consts::TAU * k as f64 / TURN_STEPS as f64;
                let turned = Proposal {
                    pose: c.proposal.pose.turned_about_vertical(&centre, angle),
                    focal_px: c.proposal.focal_px,
                };
                if self.admissible(&turned) {
                    turns.push(Turn {
                        proposal: turned,
                        inliers: c.inliers,
                        d_cost: c.d_cost,
                        parent: i,
                    });
                }
            }
        }
        turns
    }

    /// The best [`SessionOptions::turn_keep`] screened turns of each parent join the scored
    /// candidates to be refined, without G(P) (their verification scores them; until then they
    /// carry the parent's SVM score).
    pub(super) fn choose_turns(&mut self) {
        let mut parents: Vec<usize> = self.turns.iter().map(|t| t.parent).collect();
        parents.dedup();
        for parent in parents {
            let mut mine: Vec<usize> = (0..self.turns.len())
                .filter(|&j| self.turns[j].parent == parent)
                .collect();
            mine.sort_by(|&a, &b| {
                self.turn_scores[b]
                    .total_cmp(&self.turn_scores[a])
                    .then(a.cmp(&b))
            });
            for &j in mine.iter().take(self.options.turn_keep) {
                let Turn {
                    proposal,
                    inliers,
                    d_cost,
                    ..
                } = self.turns[j];
                let score = self.scored[parent].score;
                self.turn_refine.push(self.scored.len());
                self.scored.push(ScoredCandidate {
                    proposal,
                    inliers,
                    d_cost,
                    features: Vec::new(),
                    score,
                    refined: false,
                    coverage: None,
                    coverages: None,
                    contrast: None,
                });
            }
        }
    }
}
