//! The calibrated confidence of a detection: an estimate of P(symmetric Eq. 9 < 0.1) from its
//! verification score `s` and its margin `m` over the best other detection of the same photo,
//!
//! `confidence = σ(b + w_s·s + w_m·clamp(m, −c, c))`, σ the logistic function,
//!
//! logistic (Platt) calibration: J. Platt, "Probabilistic Outputs for Support Vector Machines and
//! Comparisons to Regularized Likelihood Methods", 1999, with the margin as a second input because
//! a pose that stands out from the other hypotheses of its photo is more often right than one that
//! merely scores high. The weights are fitted by `scripts/fit_confidence.py` on the training
//! scenes of every domain (the project's own renderer and the path-traced one) and on photographs
//! without the object (every detection there is wrong), and shipped as `data/confidence.json`.
//! The score alone does not transfer between domains (on path-traced scenes the correct tops
//! score lower), which is why the fit sees both.
//!
//! With the focal length estimated the same score means less (a pose can explain the photo's edges
//! at a focal length 10 % off and still be wrong by Eq. 9), so that mode has its own calibration,
//! `data/confidence-unknown-focal.json`, fitted the same way on detections made without the focal
//! length ([`Calibration::shipped_for`]).

use super::ScoreError;

/// The confidence from which finepose calls an object found (the page's "found" / "unsure").
pub const FOUND_CONFIDENCE: f64 = 0.5;

/// The calibration shipped with the crate, for a known focal length.
const SHIPPED: &str = include_str!("../../data/confidence.json");

/// The calibration shipped for an estimated focal length.
const SHIPPED_UNKNOWN_FOCAL: &str = include_str!("../../data/confidence-unknown-focal.json");

/// The logistic calibration of the verification score (JSON form of `data/confidence.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Calibration {
    /// The constant term b.
    pub bias: f64,
    /// The weight of the verification score.
    pub score: f64,
    /// The weight of the clamped margin over the best other detection.
    pub margin: f64,
    /// The margin's clamp c (score units); a detection alone in its photo has margin c.
    pub margin_cap: f64,
    /// How it was fitted (free text: data, counts, figures).
    #[serde(default)]
    pub note: String,
}

impl Calibration {
    /// The calibration shipped in `data/confidence.json` (the focal length known).
    pub fn shipped() -> Result<Self, ScoreError> {
        Self::from_json(SHIPPED)
    }

    /// The shipped calibration of a session whose focal length is known (`data/confidence.json`)
    /// or estimated (`data/confidence-unknown-focal.json`).
    pub fn shipped_for(focal_known: bool) -> Result<Self, ScoreError> {
        Self::from_json(if focal_known {
            SHIPPED
        } else {
            SHIPPED_UNKNOWN_FOCAL
        })
    }

    /// Parses and checks the JSON form (every number finite, the cap positive).
    pub fn from_json(text: &str) -> Result<Self, ScoreError> {
        let c: Self =
            serde_json::from_str(text).map_err(|e| ScoreError::BadWeights(e.to_string()))?;
        if ![c.bias, c.score, c.margin].iter().all(|v| v.is_finite())
            || !c.margin_cap.is_finite()
            || c.margin_cap <= 0.0
        {
            return Err(ScoreError::BadWeights(
                "a calibration weight is not finite (or the margin cap is not positive)".into(),
            ));
        }
        Ok(c)
    }

    /// The confidence in [0, 1] of a detection scoring `score` when the best other detection of
    /// the photo scores `best_other` (`None` when it is alone).
    pub fn confidence(&self, score: f64, best_other: Option<f64>) -> f64 {
        let cap = self.margin_cap;
        let margin = best_other.map_or(cap, |o| (score - o).clamp(-cap, cap));
        let z = self.bias + self.score * score + self.margin * margin;
        if !z.is_finite() {
            return 0.0;
        }
        // The deterministic exp: the same last bits natively and in wasm (tests compare them).
        1.0 / (1.0 + crate::geometry::det::exp(-z))
    }

    /// The confidences of scores reported together (one photo, one model), in their order: each
    /// against the best of the others.
    pub fn confidences(&self, scores: &[f64]) -> Vec<f64> {
        scores
            .iter()
            .enumerate()
            .map(|(i, &s)| {
                let other = scores
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, &o)| o)
                    .fold(None, |m: Option<f64>, o| Some(m.map_or(o, |m| m.max(o))));
                self.confidence(s, other)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cal() -> Calibration {
        Calibration {
            bias: -8.0,
            score: 2.0,
            margin: 1.0,
            margin_cap: 2.0,
            note: String::new(),
        }
    }

    #[test]
    fn confidence_is_the_logistic_of_score_and_clamped_margin() {
        let c = cal();
        // z = -8 + 2·4 + 1·0.5 = 0.5.
        let p = c.confidence(4.0, Some(3.5));
        assert!((p - 1.0 / (1.0 + (-0.5f64).exp())).abs() < 1e-12, "{p}");
        // A margin beyond the cap counts as the cap; alone, the cap.
        assert_eq!(c.confidence(4.0, Some(-10.0)), c.confidence(4.0, None));
        assert_eq!(c.confidence(4.0, Some(10.0)), c.confidence(4.0, Some(6.0)));
        assert!(c.confidence(4.0, Some(10.0)) < c.confidence(4.0, Some(3.9)));
        assert_eq!(c.confidence(f64::NAN, None), 0.0);
    }

    #[test]
    fn confidences_compare_each_score_with_the_best_other() {
        let c = cal();
        let got = c.confidences(&[5.0, 4.0, 1.0]);
        assert_eq!(got[0], c.confidence(5.0, Some(4.0)));
        assert_eq!(got[1], c.confidence(4.0, Some(5.0)));
        assert_eq!(got[2], c.confidence(1.0, Some(5.0)));
        assert!(got[0] > got[1] && got[1] > got[2]);
        assert_eq!(c.confidences(&[3.0]), vec![c.confidence(3.0, None)]);
    }

    #[test]
    fn the_shipped_calibration_loads_and_is_monotone_in_the_score() {
        let c = Calibration::shipped().expect("data/confidence.json");
        assert!(
            c.score > 0.0,
            "a higher score must mean more confidence: {c:?}"
        );
        let p = c.confidence(3.0, Some(2.0));
        assert!((0.0..=1.0).contains(&p));
    }

    /// Both modes' calibrations load, and the estimated focal length's is the more cautious: the
    /// same score and margin give it less confidence (it was fitted on detections of which fewer
    /// are right).
    #[test]
    fn the_estimated_focal_lengths_calibration_is_more_cautious() {
        let known = Calibration::shipped_for(true).expect("data/confidence.json");
        let estimated =
            Calibration::shipped_for(false).expect("data/confidence-unknown-focal.json");
        assert_eq!(known, Calibration::shipped().expect("data/confidence.json"));
        assert!(estimated.score > 0.0, "{estimated:?}");
        for (score, other) in [(2.0, Some(0.0)), (3.0, Some(1.0)), (4.0, None)] {
            assert!(
                estimated.confidence(score, other) < known.confidence(score, other),
                "score {score}, other {other:?}"
            );
        }
    }

    #[test]
    fn a_broken_calibration_is_an_error() {
        assert!(Calibration::from_json("{}").is_err());
        let bad = r#"{"bias": 1, "score": 1, "margin": 1, "margin_cap": 0}"#;
        assert!(Calibration::from_json(bad).is_err());
    }
}
