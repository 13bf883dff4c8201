//! The end of a session and what it shows: the reported detections ([`Session::finish`], the final
//! NMS and the confidences), the best so far and stopping early, and the borrowed views of each
//! stage's work (edge maps, pyramid, points, correspondences, candidates, the model and photo).

use super::{Cursor, ScoredCandidate, Session};
use crate::detect::TemplateHit;
use crate::detect::lda::TemplateBank;
use crate::detection::{BBox, Detection, Detections};
use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera};
use crate::geometry::pose_error::pose_error;
#[cfg(doc)]
use crate::image::canny::CannyParams;
use crate::image::canny::EdgeMap;
use crate::image::decode::Photo;
use crate::image::hog::HogPyramid;
use crate::model::interest::InterestPoint;
use crate::model::mesh::Mesh;
use crate::render::stand_in::StandInCheck;
use crate::score::nms::box_iou;
use crate::score::{NmsOptions, PhotoFeatures};

impl Session {
    /// With a given start ([`SessionOptions::initial`](super::SessionOptions::initial)), the
    /// detection reported first: of the verified candidates whose pose is within the NMS's Eq. 9
    /// bound of the start (the start itself, refined, always among them), the best verified. The
    /// answer the user asked for is the best pose where they put the model: the refinement of one
    /// start can stop at a worse pose than a candidate of the search beside it (on the LACK test
    /// scene the refined start scored −0.24 at Eq. 9 0.026 from the truth, a search candidate
    /// 2.39 at 0.019; with a pixel of its render changed the refined start ended at 0.087).
    /// `None` without a start, or when the start was not verified.
    // The Eq. 9 is the plain one: a symmetric twin of the start is another pose of the model.
    fn answer_to_the_start(&self, verified: &[usize]) -> Option<usize> {
        let (start, _) = self.options.initial?;
        self.scored.first()?.coverage?;
        let bound = NmsOptions::default().max_pose_error;
        let score = |i: usize| self.verified_score(i);
        let mut answer = 0;
        for &i in verified {
            let near =
                pose_error(self.pose_points(), &self.scored[i].proposal.pose, &start) < bound;
            if i != 0 && near && score(i) > score(answer) {
                answer = i;
            }
        }
        Some(answer)
    }

    /// Candidate `i`'s verification score; −∞ when it has none (or NaN).
    fn verified_score(&self, i: usize) -> f64 {
        self.scored[i]
            .coverage
            .filter(|v| !v.is_nan())
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// Whether the final NMS would suppress verified candidate `i` under `answer` (the answer to
    /// a given start, reported first whatever its score) at no higher a score: the answer itself,
    /// its duplicates (Eq. 9 within the NMS's bound), a symmetric twin or a worse reading of its
    /// region (boxes overlapping beyond the NMS's bound). A pose verified above it stays: the
    /// user's alternative (a wrong front's better turn).
    fn under_answer(&self, i: usize, answer: usize) -> bool {
        let nms = NmsOptions::default();
        let (c, a) = (&self.scored[i], &self.scored[answer]);
        let same = pose_error(self.pose_points(), &c.proposal.pose, &a.proposal.pose)
            < nms.max_pose_error
            || box_iou(&self.nms_box(c), &self.nms_box(a)) > nms.max_iou;
        i == answer || (same && self.verified_score(i) <= self.verified_score(answer))
    }

    /// The detections: the final NMS over the verified candidates (the answer to a given start
    /// first, [`Self::answer_to_the_start`]), each with
    /// its calibrated confidence, in the original photo's pixels.
    pub(super) fn finish(&mut self) {
        let (w, h) = self.size();
        let s = self.photo.scale;
        // The final NMS (poses and boxes) over the verified candidates, best coverage first.
        let verified: Vec<usize> = self
            .kept
            .iter()
            .chain(&self.turn_refine)
            .copied()
            .filter(|&i| self.scored[i].coverage.is_some())
            .collect();
        // With a given start, its answer goes first and the NMS runs over what it leaves.
        let answer = self.answer_to_the_start(&verified);
        let rest: Vec<usize> = match answer {
            Some(a) => verified
                .iter()
                .copied()
                .filter(|&i| !self.under_answer(i, a))
                .collect(),
            None => verified.clone(),
        };
        let mut order =
            self.suppress_by(&rest, |s| s.coverage.unwrap_or(0.0), &NmsOptions::default());
        if let Some(a) = answer {
            order.insert(0, a);
        }
        // Each reported detection's confidence compares it with the best of the others; the
        // runner-up counts even when only the top is reported.
        let scores: Vec<f64> = order
            .iter()
            .take(self.options.report_top.max(2))
            .map(|&i| self.scored[i].coverage.unwrap_or(0.0))
            .collect();
        let confidences = self.calibration.confidences(&scores);
        let mut reported = Vec::new();
        let detections = order
            .iter()
            .zip(confidences)
            .take(self.options.report_top)
            .filter_map(|(&i, confidence)| {
                let c = &self.scored[i];
                let cam = Camera {
                    intrinsics: Intrinsics::new(c.proposal.focal_px, w, h).ok()?,
                    pose: c.proposal.pose,
                };
                let r = self.renderer.render(&self.mesh, &cam);
                let b = r.image_bbox()?;
                reported.push(i);
                // Report in the original photo's pixels: the pose is unchanged, f and boxes scale.
                Some(Detection {
                    model: self.options.model_name.clone(),
                    score: c.coverage.unwrap_or(0.0),
                    pose: c.proposal.pose,
                    focal_px: c.proposal.focal_px / s,
                    bbox: BBox {
                        x0: b[0] as f64 / s,
                        y0: b[1] as f64 / s,
                        x1: b[2] as f64 / s,
                        y1: b[3] as f64 / s,
                    },
                    confidence: Some(confidence),
                })
            })
            .collect();
        self.reported = reported;
        let focal_source = Some(
            if self.options.focal_px.is_some() {
                "given"
            } else {
                "estimated"
            }
            .to_owned(),
        );
        self.result = Some(Detections {
            detections,
            timings_ms: Default::default(),
            focal_source,
            stopped: false,
        });
    }

    /// The best verified detection so far (by the verification score), while the refinement runs
    /// and after: what the page draws before the end; the first answer ([`Session::early_answer`])
    /// until the refinement has verified one.
    pub fn best_so_far(&self) -> Option<&ScoredCandidate> {
        self.kept
            .iter()
            .chain(&self.turn_refine)
            .filter_map(|&i| self.scored.get(i))
            .filter(|c| c.coverage.is_some())
            .max_by(|a, b| {
                a.coverage
                    .unwrap_or(0.0)
                    .total_cmp(&b.coverage.unwrap_or(0.0))
            })
            .or_else(|| self.early_answer())
    }

    /// Ends the run now, keeping what is verified: the detections are those of the end
    /// (the final NMS, the confidences) over the candidates verified so far, marked
    /// [`Detections::stopped`]; after the end, the result as it is. `None` (and the session goes on)
    /// while nothing is verified yet.
    pub fn stop(&mut self) -> Option<&Detections> {
        if self.result.is_none() {
            self.best_so_far()?;
            // The first answer joins the verified candidates the end ranks.
            if let Some(c) = self.early_answer().cloned() {
                self.kept.push(self.scored.len());
                self.scored.push(c);
            }
            self.job = None;
            self.refiner = None;
            self.finish();
            if let Some(r) = self.result.as_mut() {
                r.stopped = true;
            }
            self.cursor = Cursor::Done;
        }
        self.result.as_ref()
    }

    /// The detections, once finished (timings are the caller's to fill in).
    pub fn result(&self) -> Option<&Detections> {
        self.result.as_ref()
    }

    // Stage views (for the page and for teaching): borrowed, never copied.

    /// The photo's plain Canny map (OpenCV's, automatic thresholds), once computed: the page's
    /// view, and the map a given start is refined on; everything else reads
    /// [`Self::inhibited_edge_map`].
    pub fn plain_edge_map(&self) -> Option<&EdgeMap> {
        self.plain_edges.as_ref()
    }

    /// The edge map after surround inhibition ([`CannyParams::inhibited`]): what the detectors,
    /// the refinement, the coverages and G(P) read, once computed.
    pub fn inhibited_edge_map(&self) -> Option<&EdgeMap> {
        self.features
            .as_ref()
            .map(|f| &f.edges)
            .or(self.parts.edges.as_ref())
    }

    /// The HOG pyramid of the edge map (8-px cells, level 0 at the working size), once computed.
    pub fn hog_pyramid(&self) -> Option<&HogPyramid> {
        self.pyramid.as_ref()
    }

    /// The 3D interest points, once chosen.
    pub fn interest_points(&self) -> &[InterestPoint] {
        &self.points
    }

    /// The 2D detections of the LDA templates, once matched.
    pub fn correspondences(&self) -> &[TemplateHit] {
        &self.detections2d
    }

    /// The LDA templates with their points and clusters, once all are trained (from the
    /// correspondences stage on).
    pub fn template_bank(&self) -> Option<&TemplateBank> {
        self.bank.as_ref()
    }

    /// Scored candidates so far, in scoring order.
    pub fn scored(&self) -> &[ScoredCandidate] {
        &self.scored
    }

    /// Candidates from RANSAC waiting for scoring (pose, inliers, D).
    pub fn candidates(&self) -> Vec<(ModelToCamera, f64, usize)> {
        if !self.raw.is_empty() {
            return self
                .raw
                .iter()
                .map(|c| (c.proposal.pose, c.proposal.focal_px, c.inliers))
                .collect();
        }
        self.searches
            .iter()
            .flat_map(|s| {
                s.candidates()
                    .iter()
                    .map(|c| (c.pose, c.focal_px, c.inliers.len()))
            })
            .collect()
    }

    /// The photo's features (edges, distance transform, fine HOG, superpixels, LBP), once computed.
    pub fn photo_features(&self) -> Option<&PhotoFeatures> {
        self.features.as_ref()
    }

    /// The model as given.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// What the pipeline renders in place of a heavy model up to the refinement, once the model
    /// stage has run: its triangles and how it compares with the model
    /// ([`crate::render::stand_in`]); `None` for a model rendered as it is.
    pub fn stand_in(&self) -> Option<(usize, &StandInCheck)> {
        self.stand_in.as_ref().map(|(c, n)| (*n, c))
    }

    /// The working photo.
    pub fn photo(&self) -> &Photo {
        &self.photo
    }
}
