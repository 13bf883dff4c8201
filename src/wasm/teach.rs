//! What a finished run answers for teaching (issue 29), as [`Detector`] methods: the score of any
//! pose by term ([`Detector::score_pose`], the page's live score while the sliders move), a
//! refinement from it ([`Detector::snap_pose`]), every verified candidate's features (the ablation
//! of the score's terms, [`Detector::candidate_terms`]), Eq. 9 of each search candidate against a
//! detection (Fig. 7 on the photo at hand, [`Detector::search_errors`]) and the counts the guided
//! walk names ([`Detector::walk_counts`]); and the slider settings of a pose ([`view_from_pose`]).

use super::{Detector, Model, PoseIn, camera_of, js_error, to_js};
use crate::session::{PENDING_TERMS, Session, VERIFY_NAMES};
use serde::Serialize;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(typescript_custom_section)]
const TS_TEACH: &str = r#"
/** `Detector.scorePose(pose)`: the pose's verification score by term (`terms[i] = weights[i] · features[i]`). */
export interface PoseTerms {
  names: string[];
  weights: number[];
  features: number[];
  terms: number[];
  /** The verification score (the sum of `terms`), the reported score's scale; null while terms are pending. */
  score: number | null;
  /** The correspondences that agree with the pose (counted at it). */
  inliers: number;
  /** The indices of the terms not computed yet (`quickPoseTerms`: G(P)'s and the SVM's; 0 in `terms`). */
  pending: number[];
}

/** `Detector.candidateTerms()`: every verified candidate, in the order verified. */
export interface CandidateTerms {
  names: string[];
  weights: number[];
  candidates: { features: number[]; score: number; reported: number; pose: Pose }[];
}

/** `Detector.walkCounts()`: how much each stage made. */
export interface WalkCounts {
  points: number;
  templates: number;
  hits: number;
  searched: number;
  scored: number;
  verified: number;
  reported: number;
}
"#;

#[derive(Serialize)]
struct PoseTermsJs {
    names: Vec<&'static str>,
    weights: Vec<f64>,
    features: Vec<f64>,
    terms: Vec<f64>,
    score: Option<f64>,
    inliers: usize,
    pending: Vec<usize>,
}

impl PoseTermsJs {
    fn new(
        features: &[f64],
        weights: &[f64],
        score: Option<f64>,
        inliers: usize,
        pending: Vec<usize>,
    ) -> Self {
        Self {
            names: VERIFY_NAMES.to_vec(),
            weights: weights.to_vec(),
            features: features.to_vec(),
            terms: features.iter().zip(weights).map(|(a, w)| a * w).collect(),
            score,
            inliers,
            pending,
        }
    }
}

#[derive(Serialize)]
struct CandidateJs {
    features: Vec<f64>,
    score: f64,
    /// Its rank among the reported detections, or -1.
    reported: i64,
    pose: PoseOut,
}

#[derive(Serialize)]
struct CandidateTermsJs {
    names: Vec<&'static str>,
    weights: Vec<f64>,
    candidates: Vec<CandidateJs>,
}

#[derive(Serialize)]
struct PoseOut {
    #[serde(rename = "R")]
    r: [[f64; 3]; 3],
    t: [f64; 3],
    f: f64,
}

#[derive(Serialize)]
struct WalkCountsJs {
    points: usize,
    templates: usize,
    hits: usize,
    searched: usize,
    scored: usize,
    verified: usize,
    reported: usize,
}

/// A pose from JS (`{R, t, f}`, working pixels).
fn pose_in(pose: JsValue) -> Result<(crate::ModelToCamera, f64), JsError> {
    let p: PoseIn = serde_wasm_bindgen::from_value(pose).map_err(js_error)?;
    let m = crate::ModelToCamera::from_rows(p.r, p.t).map_err(js_error)?;
    if !(p.f.is_finite() && p.f > 0.0) {
        return Err(JsError::new(&format!(
            "the focal length must be a positive number of pixels (got {})",
            p.f
        )));
    }
    Ok((m, p.f))
}

fn pose_out(pose: &crate::ModelToCamera, f: f64) -> PoseOut {
    PoseOut {
        r: pose.rows(),
        t: pose.t_array(),
        f,
    }
}

/// The slider settings (`OrbitView`: azimuth, elevation, roll, distance, focal, x, y, in the pixels
/// of `width × height`) that give `pose` exactly: the inverse of `poseFromOrbit`.
#[wasm_bindgen(js_name = viewFromPose, unchecked_return_type = "OrbitView")]
pub fn view_from_pose(
    model: &Model,
    #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
    width: u32,
    height: u32,
) -> Result<JsValue, JsError> {
    let camera = camera_of(pose, width, height)?;
    to_js(&crate::preview::preview_view_of(&model.mesh, &camera))
}

fn reported_rank(session: &Session, index: usize) -> i64 {
    (0..)
        .map_while(|r| session.reported_index(r))
        .position(|i| i == index)
        .map_or(-1, |r| r as i64)
}

#[wasm_bindgen]
impl Detector {
    /// The verification score of `pose` (`{R, t, f}`, working pixels) by term, once the run has
    /// finished: the same code that verified the detections, on the same photo features
    /// (`PoseTerms`; the inliers are counted at the pose). Throws before the end.
    #[wasm_bindgen(js_name = scorePose, unchecked_return_type = "PoseTerms")]
    pub fn score_pose(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
    ) -> Result<JsValue, JsError> {
        let (pose, f) = pose_in(pose)?;
        let s = self.session.score_pose(pose, f).map_err(js_error)?;
        let weights = self.session.weights().verify;
        to_js(&PoseTermsJs::new(
            &s.features,
            &weights,
            Some(s.score),
            s.candidate.inliers,
            Vec::new(),
        ))
    }

    /// The terms of `pose` one render gives, at once (`PoseTerms` with `pending` the indices of
    /// G(P)'s terms and the SVM score's, 0 here, and `score` null): the live score's first answer,
    /// [`Self::score_pose`] the full one. Throws before the end.
    #[wasm_bindgen(js_name = quickPoseTerms, unchecked_return_type = "PoseTerms")]
    pub fn quick_pose_terms(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
    ) -> Result<JsValue, JsError> {
        let (pose, f) = pose_in(pose)?;
        let q = self
            .session
            .quick_pose_features(pose, f)
            .map_err(js_error)?;
        let weights = self.session.weights().verify;
        to_js(&PoseTermsJs::new(
            &q.features,
            &weights,
            None,
            q.inliers,
            PENDING_TERMS.to_vec(),
        ))
    }

    /// `pose` refined on the photo's edges (a candidate's refinement from it), once finished:
    /// `{R, t, f}`. Throws before the end.
    #[wasm_bindgen(js_name = snapPose, unchecked_return_type = "Pose")]
    pub fn snap_pose(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
    ) -> Result<JsValue, JsError> {
        let (pose, f) = pose_in(pose)?;
        let (p, f) = self.session.snap_pose(pose, f).map_err(js_error)?;
        to_js(&pose_out(&p, f))
    }

    /// Every verified candidate (the set the end ranks), in the order verified, with its
    /// verification features, score, pose and rank among the reported (-1: suppressed or not
    /// reported): `CandidateTerms`.
    #[wasm_bindgen(js_name = candidateTerms, unchecked_return_type = "CandidateTerms")]
    pub fn candidate_terms(&self) -> Result<JsValue, JsError> {
        let candidates = self
            .session
            .verified_candidates()
            .into_iter()
            .map(|(i, c, x)| CandidateJs {
                features: x.to_vec(),
                score: c.coverage.unwrap_or(0.0),
                reported: reported_rank(&self.session, i),
                pose: pose_out(&c.proposal.pose, c.proposal.focal_px),
            })
            .collect();
        to_js(&CandidateTermsJs {
            names: VERIFY_NAMES.to_vec(),
            weights: self.session.weights().verify.to_vec(),
            candidates,
        })
    }

    /// Eq. 9 of each candidate of the search, in its own order, against reported detection `rank`
    /// (Fig. 7 for this photo); empty before the end.
    #[wasm_bindgen(js_name = searchErrors)]
    pub fn search_errors(&self, rank: usize) -> Vec<f64> {
        self.session.search_errors(rank)
    }

    /// How much each stage made (`WalkCounts`): interest points, templates, detector hits,
    /// candidates of the search, scored, verified and reported candidates.
    #[wasm_bindgen(js_name = walkCounts, unchecked_return_type = "WalkCounts")]
    pub fn walk_counts(&self) -> Result<JsValue, JsError> {
        let s = &self.session;
        to_js(&WalkCountsJs {
            points: s.interest_points().len(),
            templates: s.template_bank().map_or(0, |b| b.templates.len()),
            hits: s.correspondences().len(),
            searched: s.searched_count(),
            scored: s.scored().len(),
            verified: s.verified_candidates().len(),
            reported: s.result().map_or(0, |r| r.detections.len()),
        })
    }
}
