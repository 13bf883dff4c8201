//! The linear SVM of Eq. 1: `score(x) = wᵀ z(x) + b` with `z` the standardised features
//! (`z_k = (x_k − mean_k) / scale_k`), higher is better. Standardisation is stored with the weights.
//!
//! Training: dual coordinate descent for the L2-regularised, L1-loss (hinge) SVM — C.-J. Hsieh,
//! K.-W. Chang, C.-J. Lin, S. S. Keerthi, S. Sundararajan, "A Dual Coordinate Descent Method for
//! Large-scale Linear SVM", ICML 2008, Algorithm 1 (the LIBLINEAR solver), with the bias as an extra
//! constant feature (regularised, as LIBLINEAR does) and optional class weights `C₊ = C·n₋/n₊` for
//! the few positives among many candidates. The order of coordinates per epoch is a shuffle from a
//! seeded [`Pcg32`], so training is deterministic. Written here (60 lines) rather than taken from
//! `linfa-svm` (an SMO kernel solver with a heavy dependency tree) because the projected-gradient
//! update is short and this keeps wasm builds free of BLAS-style dependencies.
//!
//! The shipped weights are `data/svm.json`, embedded with `include_str!` ([`LinearSvm::shipped`]),
//! written by `finepose train svm`.

use super::ScoreError;
use crate::rng::Pcg32;

/// The weights file shipped with the crate.
const SHIPPED: &str = include_str!("../../data/svm.json");

/// Training parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SvmParams {
    /// The cost C of a margin violation. Default: 1.
    pub c: f64,
    /// Weigh positives by n₋/n₊ so both classes weigh the same. Default: true.
    pub balance: bool,
    /// Largest number of passes over the data. Default: 1000.
    pub max_epochs: u32,
    /// Stop when the projected gradient's spread (max − min) falls below this. Default: 0.01.
    pub tolerance: f64,
    /// Seed of the coordinate order. Default: 1.
    pub seed: u64,
}

impl Default for SvmParams {
    fn default() -> Self {
        Self {
            c: 1.0,
            balance: true,
            max_epochs: 1000,
            tolerance: 0.01,
            seed: 1,
        }
    }
}

impl SvmParams {
    /// These parameters with another C. Default: 1.
    #[must_use]
    pub fn c(mut self, c: f64) -> Self {
        self.c = c;
        self
    }
}

/// A trained linear scorer with its feature standardisation (JSON form of `data/svm.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearSvm {
    /// Feature names, in order (for [`super::features::FEATURE_NAMES`] vectors).
    pub names: Vec<String>,
    /// Per-feature mean subtracted before weighting.
    pub mean: Vec<f64>,
    /// Per-feature divisor (standard deviation, 1 for a constant feature).
    pub scale: Vec<f64>,
    /// Weights on the standardised features.
    pub weights: Vec<f64>,
    /// Bias.
    pub bias: f64,
    /// The C it was trained with.
    pub c: f64,
    /// How it was made (free text: data, seeds, validation figures).
    #[serde(default)]
    pub note: String,
}

impl LinearSvm {
    /// The weights shipped in `data/svm.json`.
    pub fn shipped() -> Result<Self, ScoreError> {
        Self::from_json(SHIPPED)
    }

    /// Parses and checks the JSON form (all vectors the same length, every number finite).
    pub fn from_json(text: &str) -> Result<Self, ScoreError> {
        let s: Self =
            serde_json::from_str(text).map_err(|e| ScoreError::BadWeights(e.to_string()))?;
        let n = s.weights.len();
        if s.mean.len() != n || s.scale.len() != n || s.names.len() != n {
            return Err(ScoreError::BadWeights(format!(
                "{} names, {} means, {} scales and {} weights; they must be as many",
                s.names.len(),
                s.mean.len(),
                s.scale.len(),
                n
            )));
        }
        let finite = s
            .mean
            .iter()
            .chain(&s.weights)
            .chain(std::iter::once(&s.bias))
            .all(|v| v.is_finite());
        if !finite || !s.scale.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(ScoreError::BadWeights(
                "a weight, mean or scale is not finite (or a scale is not positive)".into(),
            ));
        }
        Ok(s)
    }

    /// The JSON form.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// `wᵀ z(x) + b`, higher is better.
    pub fn score(&self, x: &[f64]) -> Result<f64, ScoreError> {
        if x.len() != self.weights.len() {
            return Err(ScoreError::Dimension {
                expected: self.weights.len(),
                got: x.len(),
            });
        }
        Ok(self.bias
            + x.iter()
                .zip(&self.mean)
                .zip(&self.scale)
                .zip(&self.weights)
                .map(|(((v, m), s), w)| w * (v - m) / s)
                .sum::<f64>())
    }

    /// Trains on rows `x` (one feature vector each) with labels `y` (true = positive).
    pub fn fit(
        x: &[Vec<f64>],
        y: &[bool],
        names: &[&str],
        params: &SvmParams,
    ) -> Result<Self, ScoreError> {
        let d = names.len();
        if x.len() != y.len() || x.is_empty() {
            return Err(ScoreError::BadTraining(format!(
                "{} rows and {} labels",
                x.len(),
                y.len()
            )));
        }
        if let Some(r) = x.iter().find(|r| r.len() != d) {
            return Err(ScoreError::Dimension {
                expected: d,
                got: r.len(),
            });
        }
        if x.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ScoreError::BadTraining(
                "a feature value is not finite".into(),
            ));
        }
        let n_pos = y.iter().filter(|&&v| v).count();
        let n_neg = y.len() - n_pos;
        if n_pos == 0 || n_neg == 0 {
            return Err(ScoreError::BadTraining(format!(
                "{n_pos} positives and {n_neg} negatives; both classes are needed"
            )));
        }
        if !(params.c > 0.0 && params.c.is_finite()) {
            return Err(ScoreError::BadTraining(format!(
                "C must be positive and finite (got {})",
                params.c
            )));
        }
        let n = x.len() as f64;
        let mean: Vec<f64> = (0..d)
            .map(|k| x.iter().map(|r| r[k]).sum::<f64>() / n)
            .collect();
        let scale: Vec<f64> = (0..d)
            .map(|k| {
                let v = x.iter().map(|r| (r[k] - mean[k]).powi(2)).sum::<f64>() / n;
                if v > 1e-18 { v.sqrt() } else { 1.0 }
            })
            .collect();
        // Standardised rows with the constant 1 appended for the bias.
        let z: Vec<Vec<f64>> = x
            .iter()
            .map(|r| {
                r.iter()
                    .zip(&mean)
                    .zip(&scale)
                    .map(|((v, m), s)| (v - m) / s)
                    .chain(std::iter::once(1.0))
                    .collect()
            })
            .collect();
        let (c_pos, c_neg) = if params.balance {
            (params.c * n_neg as f64 / n_pos as f64, params.c)
        } else {
            (params.c, params.c)
        };
        let ys: Vec<f64> = y.iter().map(|&v| if v { 1.0 } else { -1.0 }).collect();
        let upper: Vec<f64> = y.iter().map(|&v| if v { c_pos } else { c_neg }).collect();
        let qii: Vec<f64> = z.iter().map(|r| r.iter().map(|v| v * v).sum()).collect();
        let mut alpha = vec![0.0f64; z.len()];
        let mut w = vec![0.0f64; d + 1];
        let mut order: Vec<usize> = (0..z.len()).collect();
        let mut rng = Pcg32::new(params.seed, 0x5eed);
        for _ in 0..params.max_epochs {
            for i in (1..order.len()).rev() {
                order.swap(i, rng.below(i as u32 + 1) as usize);
            }
            let (mut pg_max, mut pg_min) = (f64::NEG_INFINITY, f64::INFINITY);
            for &i in &order {
                // Hsieh et al. 2008, Algorithm 1: G = y_i wᵀx_i − 1, projected onto [0, U].
                let g = ys[i] * z[i].iter().zip(&w).map(|(a, b)| a * b).sum::<f64>() - 1.0;
                let pg = if alpha[i] == 0.0 {
                    g.min(0.0)
                } else if alpha[i] == upper[i] {
                    g.max(0.0)
                } else {
                    g
                };
                pg_max = pg_max.max(pg);
                pg_min = pg_min.min(pg);
                if pg.abs() > 1e-12 && qii[i] > 0.0 {
                    let old = alpha[i];
                    alpha[i] = (old - g / qii[i]).clamp(0.0, upper[i]);
                    let step = (alpha[i] - old) * ys[i];
                    for (wk, zk) in w.iter_mut().zip(&z[i]) {
                        *wk += step * zk;
                    }
                }
            }
            if pg_max - pg_min < params.tolerance {
                break;
            }
        }
        let bias = w.pop().unwrap_or(0.0);
        Ok(Self {
            names: names.iter().map(|s| s.to_string()).collect(),
            mean,
            scale,
            weights: w,
            bias,
            c: params.c,
            note: String::new(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separates_a_separable_toy_set() {
        // Two Gaussian-ish clouds in 3-D, with an irrelevant constant feature and feature scales
        // differing by 1000×: positives have x0 + x1 > 1 (in units), the third feature is noise.
        let mut rng = Pcg32::new(3, 9);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        while x.len() < 400 {
            let (a, b, c) = (
                rng.uniform(-1.0, 2.0),
                rng.uniform(-1.0, 2.0),
                rng.uniform(-1.0, 1.0),
            );
            let m = a + b - 1.0;
            if m.abs() < 0.1 {
                continue; // a margin
            }
            x.push(vec![a, 1000.0 * b, c, 7.0]);
            y.push(m > 0.0);
        }
        let svm = LinearSvm::fit(
            &x,
            &y,
            &["a", "b", "c", "k"],
            &SvmParams::default().c(100.0),
        )
        .unwrap();
        let correct = x
            .iter()
            .zip(&y)
            .filter(|(r, l)| (svm.score(r).unwrap() > 0.0) == **l)
            .count();
        assert_eq!(correct, x.len(), "a separable set must be separated");
        // The learnt direction in raw units is close to (1, 1/1000, 0).
        let raw: Vec<f64> = svm
            .weights
            .iter()
            .zip(&svm.scale)
            .map(|(w, s)| w / s)
            .collect();
        assert!((raw[1] * 1000.0 / raw[0] - 1.0).abs() < 0.2, "{raw:?}");
        assert!(raw[2].abs() < 0.2 * raw[0].abs(), "{raw:?}");
        assert_eq!(raw[3], 0.0);
        // JSON round trip and the shipped file parse.
        let back = LinearSvm::from_json(&svm.to_json()).unwrap();
        // serde_json parses floats to within an ulp (no `float_roundtrip` feature).
        assert_eq!(back.names, svm.names);
        for (a, b) in back
            .weights
            .iter()
            .chain(&back.mean)
            .zip(svm.weights.iter().chain(&svm.mean))
        {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()));
        }
        assert!(LinearSvm::shipped().is_ok());
        assert!(matches!(
            svm.score(&[1.0]),
            Err(ScoreError::Dimension { .. })
        ));
    }

    #[test]
    fn refuses_one_class_and_bad_files() {
        let x = vec![vec![1.0], vec![2.0]];
        assert!(matches!(
            LinearSvm::fit(&x, &[true, true], &["a"], &SvmParams::default()),
            Err(ScoreError::BadTraining(_))
        ));
        assert!(
            LinearSvm::from_json(
                "{\"names\":[\"a\"],\"mean\":[0],\"scale\":[0],\"weights\":[1],\"bias\":0,\"c\":1}"
            )
            .is_err()
        );
        assert!(LinearSvm::from_json("not json").is_err());
    }
}
