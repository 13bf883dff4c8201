//! The learnt scores over [`Session::verification_features`]: their features, their weights
//! ([`ScoreWeights`] and the screening's, data in `data/score_weights.json`, [`LearntWeights`]),
//! the coverage entries of a pose and the weighted sums (screening, preselection, verification).

use std::sync::OnceLock;

#[cfg(doc)]
use super::SessionOptions;
use super::{ScoredCandidate, Session, SessionError};
use crate::model::mesh::Mesh;
use crate::score::Proposal;
use crate::score::contrast::CONTRAST_DIM;
#[cfg(doc)]
use crate::score::contrast::outline_contrast;
use crate::score::refine::diagonal;

/// A rendered edge pixel is covered when a photo edge of its direction lies this close, pixels
/// (three radii: the verification score weighs them, [`ScoreWeights::verify`]).
pub(super) const COVERAGE_RADII_PX: [f32; 3] = [1.5, 3.0, 5.0];

/// Length of [`Session::verification_features`].
pub const VERIFY_DIM: usize = 19;

/// The learnt weights over [`Session::verification_features`], one set per focal-length mode (the
/// candidates' errors differ: with f unknown a pose is only as good as its focal length). Learnt by
/// `scripts/train_verify.py` (logistic regression, λ = 0.01; `--kind pre` for the preselection)
/// from `examples/collect_verify.rs` runs over 168 training scenes (seeds 101 and 102 over the
/// training photos); validation batches clean, 1 and 2: verification top-1 45 → 48 of 72 with the
/// outline's colour evidence, preselection top-16 49 → 50 (docs/history/RESULTS-log.md, session 9).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
pub struct ScoreWeights {
    /// The preselection score over unrefined candidates: it orders them (and their NMS) for
    /// refinement. Positives: Eq. 9 below 0.1 before refinement.
    pub preselect: [f64; VERIFY_DIM],
    /// The verification score over refined candidates: the reported score (a logit, higher is
    /// better). Positives: Eq. 9 below 0.1.
    pub verify: [f64; VERIFY_DIM],
}

/// The shipped weights, `data/score_weights.json`, parsed once ([`LearntWeights::shipped`]).
const SHIPPED: &str = include_str!("../../data/score_weights.json");

/// The learnt weights of the session's scores (`data/score_weights.json`, written by
/// `scripts/train_verify.py --write`): the preselection and verification weights per focal-length
/// mode ([`ScoreWeights`]) and the screening weights.
#[derive(Debug, Clone, PartialEq)]
pub struct LearntWeights {
    /// [`ScoreWeights`] with the focal length known.
    pub known_focal: ScoreWeights,
    /// [`ScoreWeights`] of their own with the focal length estimated; `None` when the known mode's
    /// serve (the file's `"unknown_focal": "known_focal"`): the shipped case (weights trained on
    /// unknown-f sessions ranked the 36 validation scenes no better; docs/history/RESULTS-log.md, session 3).
    unknown_focal: Option<ScoreWeights>,
    /// The screening score over the entries of [`Session::verification_features`] known before
    /// G(P) (oriented coverage at 1.5/3/5 px, inliers, covered edge pixels, projected size, the
    /// outline's colour evidence; the others weigh 0): which of the [`SessionOptions::score_top`]
    /// candidates get G(P). Learnt by `scripts/train_verify.py --kind pre --k 32 --lambda 0.001
    /// --columns 0,1,2,11,13,14,15,16,17` over the screened candidates (after the screening's
    /// refinement, `examples/collect_screen.rs`) of 120 training scenes (positive: Eq. 9 below
    /// 0.1): validation scenes with a positive among their top 32, 52 of 72 without the colour
    /// evidence, 53 with it (train 82 → 85 of 120; 91 have one among all 192); docs/history/RESULTS-log.md,
    /// session 9.
    pub screen: [f64; VERIFY_DIM],
}

/// The file's form of [`LearntWeights`] (other keys, such as its `note`, are ignored).
#[derive(serde::Deserialize)]
struct WeightsFile {
    known_focal: ScoreWeights,
    /// `"known_focal"` or `{"preselect": [..], "verify": [..]}`.
    unknown_focal: serde_json::Value,
    screen: [f64; VERIFY_DIM],
}

impl LearntWeights {
    /// The weights the project ships (`data/score_weights.json`, compiled in), parsed on the first
    /// call; an error naming the file when it is malformed.
    pub fn shipped() -> Result<&'static Self, SessionError> {
        static PARSED: OnceLock<Result<LearntWeights, String>> = OnceLock::new();
        PARSED
            .get_or_init(|| Self::parse(SHIPPED))
            .as_ref()
            .map_err(|message| SessionError::Stage {
                stage: "scoring",
                message: format!("data/score_weights.json: {message}"),
            })
    }

    /// Parses and checks the JSON form of `data/score_weights.json` (every array of
    /// [`VERIFY_DIM`] finite numbers).
    pub fn from_json(text: &str) -> Result<Self, SessionError> {
        Self::parse(text).map_err(|message| SessionError::Stage {
            stage: "scoring",
            message,
        })
    }

    fn parse(text: &str) -> Result<Self, String> {
        let bad = |e: serde_json::Error| format!("malformed score weights: {e}");
        let file: WeightsFile = serde_json::from_str(text).map_err(bad)?;
        let unknown_focal = match file.unknown_focal {
            serde_json::Value::String(s) if s == "known_focal" => None,
            v @ serde_json::Value::Object(_) => Some(serde_json::from_value(v).map_err(bad)?),
            v => {
                return Err(format!(
                    "malformed score weights: unknown_focal must be \"known_focal\" (the known \
                     mode's weights serve) or an object {{preselect, verify}}, not {v}"
                ));
            }
        };
        let w = Self {
            known_focal: file.known_focal,
            unknown_focal,
            screen: file.screen,
        };
        let sets = [
            ("known_focal.preselect", &w.known_focal.preselect),
            ("known_focal.verify", &w.known_focal.verify),
            ("screen", &w.screen),
        ];
        let own = w.unknown_focal.iter().flat_map(|u| {
            [
                ("unknown_focal.preselect", &u.preselect),
                ("unknown_focal.verify", &u.verify),
            ]
        });
        for (name, set) in sets.into_iter().chain(own) {
            if !set.iter().all(|v| v.is_finite()) {
                return Err(format!(
                    "malformed score weights: {name} has a number that is not finite"
                ));
            }
        }
        Ok(w)
    }

    /// [`ScoreWeights`] with the focal length estimated: the known mode's unless the file gives
    /// the unknown mode its own.
    pub fn unknown_focal(&self) -> &ScoreWeights {
        self.unknown_focal.as_ref().unwrap_or(&self.known_focal)
    }
}

/// The shipped weights; a malformed shipped file is a build of the project that cannot detect
/// (a test checks the file; [`Session::new`] reports it as an error rather than panicking).
///
/// # Panics
/// When the shipped `data/score_weights.json` is malformed.
fn shipped() -> &'static LearntWeights {
    match LearntWeights::shipped() {
        Ok(w) => w,
        Err(e) => panic!("{e}"),
    }
}

/// [`ScoreWeights`] with the focal length known (shipped, [`LearntWeights::known_focal`]).
///
/// # Panics
/// When the shipped `data/score_weights.json` is malformed (a test checks it is not).
pub fn known_focal_weights() -> &'static ScoreWeights {
    &shipped().known_focal
}

/// [`ScoreWeights`] with the focal length estimated (shipped, [`LearntWeights::unknown_focal`]:
/// today the same as [`known_focal_weights`]).
///
/// # Panics
/// When the shipped `data/score_weights.json` is malformed (a test checks it is not).
pub fn unknown_focal_weights() -> &'static ScoreWeights {
    shipped().unknown_focal()
}

/// The screening weights (shipped, [`LearntWeights::screen`]).
///
/// # Panics
/// When the shipped `data/score_weights.json` is malformed (a test checks it is not).
pub fn screen_weights() -> &'static [f64; VERIFY_DIM] {
    &shipped().screen
}

/// The coverage entries of [`ScoredCandidate::coverages`] from oriented coverage counts (zeros when
/// nothing renders): the fractions covered at [`COVERAGE_RADII_PX`], the rendered edge pixels, the
/// projected box diagonal.
pub(super) fn coverage_entries(
    mesh: &Mesh,
    pose: &Proposal,
    counts: Option<&(Vec<usize>, usize)>,
    w: u32,
    h: u32,
) -> [f64; 5] {
    let (hits, n) = counts.map_or((&[][..], 1), |(hits, n)| (&hits[..], *n));
    let frac = |i: usize| hits.get(i).copied().unwrap_or(0) as f64 / n.max(1) as f64;
    [
        frac(0),
        frac(1),
        frac(2),
        n as f64,
        diagonal(mesh, pose, w, h).unwrap_or(0.0),
    ]
}

/// Short names of the entries of [`Session::verification_features`], in order (for reports and the
/// page's score bars).
pub const VERIFY_NAMES: [&str; VERIFY_DIM] = [
    "coverage 1.5 px",
    "coverage 3 px",
    "coverage 5 px",
    "HOG cosine",
    "HOG cosine (in proposal)",
    "region",
    "chamfer τ=10",
    "chamfer τ=25",
    "chamfer τ=50",
    "chamfer τ=∞",
    "texture",
    "inliers / 20",
    "SVM score (Eq. 1)",
    "covered edge pixels (log)",
    "projected size (log)",
    "colour χ² 3 px",
    "colour χ² wide",
    "colour steps",
    "bias",
];

impl Session {
    /// The features of the verification score of a candidate (`None` before its coverages are
    /// measured, at scoring; after refinement they describe the refined pose):
    /// oriented coverage at 1.5, 3 and 5 px; G(P)'s HOG cosines, region (capped at 2), chamfers
    /// over their τ (τ = ∞ over 100 px), texture; inliers / 20; the SVM score of Eq. 1; the covered
    /// rendered edge pixels at 3 px, `ln(1 + covered / D)`, and the projected box diagonal,
    /// `ln(diagonal / D)`, with D the photo's diagonal (how much of the photo's evidence the pose
    /// explains: a small pose on a part of the object covers its few edges as well as the whole
    /// object's pose covers its many); the outline's colour evidence ([`outline_contrast`]: colour
    /// χ² across thin and wide bands, the fraction of outline pixels with a colour step); 1 (bias).
    pub fn verification_features(&self, c: &ScoredCandidate) -> Option<[f64; VERIFY_DIM]> {
        let cov = c.coverages?;
        let contrast = c.contrast.unwrap_or([0.0; CONTRAST_DIM]);
        let (w, h) = self.size();
        let photo_diagonal = ((w as f64).powi(2) + (h as f64).powi(2)).sqrt();
        let g = &c.features;
        let at = |i: usize| g.get(i).copied().unwrap_or(0.0);
        Some([
            cov[0],
            cov[1],
            cov[2],
            at(0),
            at(1),
            at(2).min(2.0),
            at(3) / 10.0,
            at(4) / 25.0,
            at(5) / 50.0,
            (at(6) / 100.0).min(2.0),
            at(7),
            c.inliers as f64 / 20.0,
            c.score,
            crate::geometry::det::ln(1.0 + cov[1] * cov[3] / photo_diagonal),
            crate::geometry::det::ln(cov[4].max(1.0) / photo_diagonal),
            contrast[0],
            contrast[1],
            contrast[2],
            1.0,
        ])
    }

    /// The weights of this session's scores (by whether the focal length is known).
    pub fn weights(&self) -> &'static ScoreWeights {
        let learnt: &'static LearntWeights = self.learnt;
        if self.known_focal().is_some() {
            &learnt.known_focal
        } else {
            learnt.unknown_focal()
        }
    }

    /// The verification score ([`ScoreWeights::verify`] over [`Session::verification_features`]).
    pub fn verification_score(&self, c: &ScoredCandidate) -> Option<f64> {
        self.weighted(c, &self.weights().verify)
    }

    /// `weights` · [`Session::verification_features`] of `c`.
    pub(super) fn weighted(&self, c: &ScoredCandidate, weights: &[f64; VERIFY_DIM]) -> Option<f64> {
        self.verification_features(c)
            .map(|x| x.iter().zip(weights).map(|(a, b)| a * b).sum())
    }

    /// The score that picks the candidates to refine ([`ScoreWeights::preselect`] over
    /// [`Session::verification_features`] of the unrefined pose).
    pub fn preselection_score(&self, c: &ScoredCandidate) -> f64 {
        self.weighted(c, &self.weights().preselect)
            .unwrap_or(f64::NEG_INFINITY)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_weights_parse_with_an_entry_per_feature() {
        let w = LearntWeights::shipped().expect("data/score_weights.json parses");
        let raw: serde_json::Value = serde_json::from_str(SHIPPED).expect("JSON");
        for key in ["/known_focal/preselect", "/known_focal/verify", "/screen"] {
            let n = raw.pointer(key).and_then(|v| v.as_array()).map(Vec::len);
            assert_eq!(n, Some(VERIFY_DIM), "{key}");
        }
        assert_eq!(VERIFY_NAMES.len(), VERIFY_DIM);
        assert_eq!(known_focal_weights(), &w.known_focal);
        assert_eq!(screen_weights(), &w.screen);
        // The bias is the last entry and the screening reads only the entries known before G(P).
        assert!(w.screen[3..11].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn the_unknown_mode_uses_the_known_modes_weights_unless_it_has_its_own() {
        let same = LearntWeights::from_json(SHIPPED).expect("parses");
        assert!(std::ptr::eq(same.unknown_focal(), &same.known_focal));
        let (zeros, ones, twos) = ([0.0; VERIFY_DIM], [1.0; VERIFY_DIM], [2.0; VERIFY_DIM]);
        let own = serde_json::json!({
            "known_focal": {"preselect": zeros, "verify": zeros},
            "unknown_focal": {"preselect": ones, "verify": twos},
            "screen": zeros,
        });
        let own = LearntWeights::from_json(&own.to_string()).expect("parses");
        assert_eq!(own.unknown_focal().verify, [2.0; VERIFY_DIM]);
        assert_eq!(own.known_focal.verify, [0.0; VERIFY_DIM]);
    }

    #[test]
    fn malformed_weights_are_an_error_that_says_what_is_wrong() {
        let short = SHIPPED
            .replacen("-5.35181", "", 1)
            .replacen("-0.387346,", "-0.387346", 1);
        let e = LearntWeights::from_json(&short)
            .expect_err("18 entries")
            .to_string();
        assert!(
            e.contains("malformed score weights") && e.contains("length"),
            "{e}"
        );
        let other = SHIPPED.replacen(
            "\"unknown_focal\": \"known_focal\"",
            "\"unknown_focal\": 3",
            1,
        );
        assert_ne!(other, SHIPPED);
        let e = LearntWeights::from_json(&other)
            .expect_err("not a mode")
            .to_string();
        assert!(e.contains("unknown_focal"), "{e}");
        let e = LearntWeights::from_json("{")
            .expect_err("not JSON")
            .to_string();
        assert!(e.contains("malformed score weights"), "{e}");
    }
}
