//! PnP: the camera pose from four or more 2D↔3D point matches, with the focal length known or not.
//!
//! - Known f ([`solve_pnp`]): P3P ([`super::p3p`], Lambda Twist) on a well-spread triplet (largest
//!   image triangle), the solution that best reprojects all the other points, then
//!   Levenberg–Marquardt ([`super::lm`]) on all points. This is OpenCV's `SOLVEPNP_P3P` + refine
//!   pattern; P3P rather than EPnP because it is exact for 4 points and needs no planar special case.
//! - Unknown f ([`solve_pnp_unknown_focal`]): a sweep over log-spaced focal lengths running the
//!   known-f hypothesis step at each, keeping the best two local minima of the summed squared
//!   reprojection error, then LM over the pose and ln f from each; the lower cost wins. The
//!   authors' labelling toolbox estimates f the same way (a sweep, then refine); a P4Pf minimal
//!   solver (Bujnak et al. 2008) would be faster but is an order of magnitude more code.
//!
//! Written here (no wasm-ready, deterministic crate with a current nalgebra exists; see
//! [`super::p3p`]). Failures are typed ([`PoseError`]), never NaN.

use super::camera::{Intrinsics, ModelToCamera};
use super::lm::{LmOptions, PointMatch, Robust, Termination, refine};
use super::p3p::p3p;
use super::{Point2, Real, Vector3, det};

/// Why a pose could not be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// Not enough matches for the solver.
    #[error("a pose needs at least {need} point matches, but only {got} were given")]
    TooFewPoints {
        /// Matches given.
        got: usize,
        /// Matches needed.
        need: usize,
    },
    /// The model points are (nearly) collinear or coincident, so the pose is not determined.
    #[error("the model points are collinear or coincident, so they do not fix a pose")]
    Degenerate,
    /// A coordinate is NaN or infinite.
    #[error("a point match holds a NaN or infinite coordinate")]
    NotFinite,
    /// No pose puts the points in front of the camera.
    #[error("no pose puts the matched points in front of the camera")]
    NoSolution,
    /// The refinement failed numerically.
    #[error("the pose refinement did not converge")]
    DidNotConverge,
    /// The focal range is empty, not positive or not finite.
    #[error("the focal range must satisfy 0 < min ≤ max < ∞ (got {min_px} to {max_px} pixels)")]
    BadFocalRange {
        /// Smallest focal length tried, pixels.
        min_px: Real,
        /// Largest focal length tried, pixels.
        max_px: Real,
    },
}

/// A solved pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PnpSolution {
    /// The pose (model to camera).
    pub pose: ModelToCamera,
    /// The focal length, pixels (the given one when it was known).
    pub focal_px: Real,
    /// Root-mean-square reprojection error over the matches, pixels.
    pub rms_px: Real,
}

/// A range of focal lengths to search, pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FocalRange {
    /// Smallest focal length, pixels.
    pub min_px: Real,
    /// Largest focal length, pixels.
    pub max_px: Real,
    /// Ratio between neighbouring focal lengths of the sweep (> 1). Default: 1.08.
    pub step_ratio: Real,
}

impl FocalRange {
    /// A checked range with the default step ratio 1.08.
    pub fn new(min_px: Real, max_px: Real) -> Result<Self, PoseError> {
        if !(min_px > 0.0 && max_px >= min_px && max_px.is_finite()) {
            return Err(PoseError::BadFocalRange { min_px, max_px });
        }
        Ok(Self {
            min_px,
            max_px,
            step_ratio: 1.08,
        })
    }

    /// The range for an image of `width` × `height` covering horizontal fields of view from about
    /// 20° to 100°: f from 0.42·W to 2.8·W.
    pub fn for_image(width: u32, height: u32) -> Self {
        let w = width.max(height).max(1) as Real;
        Self {
            min_px: 0.42 * w,
            max_px: 2.8 * w,
            step_ratio: 1.08,
        }
    }

    /// Whether a solved focal length is plausible: within half the minimum to twice the maximum
    /// (LM may leave the swept range a little; further out is a degenerate solution).
    pub fn admits(&self, focal_px: Real) -> bool {
        focal_px >= 0.5 * self.min_px && focal_px <= 2.0 * self.max_px
    }

    /// The sweep's focal lengths, log-spaced from min to max inclusive.
    pub fn samples(&self) -> Vec<Real> {
        let ratio = if self.step_ratio > 1.0 {
            self.step_ratio
        } else {
            1.08
        };
        let span = det::ln(self.max_px / self.min_px);
        let steps = ((span / det::ln(ratio)).ceil() as usize).clamp(1, 400);
        (0..=steps)
            .map(|i| self.min_px * det::exp(span * i as Real / steps as Real))
            .collect()
    }
}

/// Checks shared by both solvers: count, finiteness, collinearity.
fn check(matches: &[PointMatch]) -> Result<(), PoseError> {
    if matches.len() < 4 {
        return Err(PoseError::TooFewPoints {
            got: matches.len(),
            need: 4,
        });
    }
    if !matches.iter().all(|m| {
        m.model_xyz
            .iter()
            .chain(m.pixel.iter())
            .all(|x| x.is_finite())
    }) {
        return Err(PoseError::NotFinite);
    }
    // Scatter of the model points: collinear when the second principal axis has (almost) no spread.
    let n = matches.len() as Real;
    let mean = matches
        .iter()
        .fold(Vector3::zeros(), |a, m| a + m.model_xyz.coords)
        / n;
    let scatter = matches.iter().fold(super::Matrix3::zeros(), |a, m| {
        let d = m.model_xyz.coords - mean;
        a + d * d.transpose()
    });
    let mut ev: Vec<Real> = nalgebra::SymmetricEigen::new(scatter)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    ev.sort_by(|a, b| b.total_cmp(a));
    if !(ev[0] > 0.0) || ev[1] <= 1e-10 * ev[0] {
        return Err(PoseError::Degenerate);
    }
    Ok(())
}

/// The triplet with a large image triangle: the point farthest from the image centroid, the point
/// farthest from it, and the point making the largest triangle with those two.
fn spread_triplet(matches: &[PointMatch]) -> [usize; 3] {
    let n = matches.len() as Real;
    let c = matches
        .iter()
        .fold(Vector3::zeros().xy(), |a, m| a + m.pixel.coords)
        / n;
    let argmax = |score: &dyn Fn(&PointMatch) -> Real, skip: &[usize]| -> usize {
        let mut best = (0, Real::NEG_INFINITY);
        for (i, m) in matches.iter().enumerate() {
            let s = score(m);
            if !skip.contains(&i) && s > best.1 {
                best = (i, s);
            }
        }
        best.0
    };
    let i0 = argmax(&|m| (m.pixel.coords - c).norm_squared(), &[]);
    let p0 = matches[i0].pixel;
    let i1 = argmax(&|m| (m.pixel - p0).norm_squared(), &[i0]);
    let p1 = matches[i1].pixel;
    let i2 = argmax(
        &|m| {
            let (a, b) = (p1 - p0, m.pixel - p0);
            // Image area, plus a tie-breaker so that collinear images still pick a distinct point.
            (a.x * b.y - a.y * b.x).abs() + 1e-9 * b.norm()
        },
        &[i0, i1],
    );
    [i0, i1, i2]
}

/// Sum of squared reprojection errors (points behind the camera count as a large error).
fn sum_sq_reprojection(matches: &[PointMatch], pose: &ModelToCamera, k: &Intrinsics) -> Real {
    let big = ((k.width as Real).powi(2) + (k.height as Real).powi(2)) * 100.0;
    matches
        .iter()
        .map(|m| match k.project(&pose.apply(&m.model_xyz)) {
            Some(p) => (p - m.pixel).norm_squared().min(big),
            None => big,
        })
        .sum()
}

/// The P3P hypotheses on the spread triplet, best first by summed squared reprojection error.
fn hypotheses(
    matches: &[PointMatch],
    k: &Intrinsics,
    triplet: [usize; 3],
) -> Vec<(Real, ModelToCamera)> {
    let world = triplet.map(|i| matches[i].model_xyz);
    let rays = triplet.map(|i| k.ray(&matches[i].pixel));
    let mut out: Vec<(Real, ModelToCamera)> = p3p(&world, &rays)
        .into_iter()
        .map(|p| (sum_sq_reprojection(matches, &p, k), p))
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

fn finish(
    matches: &[PointMatch],
    start: &ModelToCamera,
    k: &Intrinsics,
    options: &LmOptions,
) -> Result<PnpSolution, PoseError> {
    let out = refine(matches, &[], start, k, options);
    match out.termination {
        Termination::Numerical | Termination::Underdetermined => {
            return Err(PoseError::DidNotConverge);
        }
        Termination::BehindCamera => return Err(PoseError::NoSolution),
        Termination::Converged | Termination::MaxIterations => {}
    }
    let kk = Intrinsics {
        focal_px: out.focal_px,
        ..*k
    };
    let rms = (sum_sq_reprojection(matches, &out.pose, &kk) / matches.len() as Real).sqrt();
    if !rms.is_finite() {
        return Err(PoseError::DidNotConverge);
    }
    Ok(PnpSolution {
        pose: out.pose,
        focal_px: out.focal_px,
        rms_px: rms,
    })
}

/// The pose from ≥ 4 point matches with known intrinsics: P3P on a spread triplet, the hypothesis
/// that best explains all matches, then LM on all matches (plain least squares, or `robust`).
pub fn solve_pnp(
    matches: &[PointMatch],
    k: &Intrinsics,
    robust: Robust,
) -> Result<PnpSolution, PoseError> {
    check(matches)?;
    let hyps = hypotheses(matches, k, spread_triplet(matches));
    let Some((_, start)) = hyps.first() else {
        return Err(PoseError::NoSolution);
    };
    finish(matches, start, k, &LmOptions::default().robust(robust))
}

/// The pose and focal length from ≥ 4 point matches in an image of `width` × `height` (principal
/// point at the centre), f searched in `range` by a sweep, then LM over pose and ln f.
pub fn solve_pnp_unknown_focal(
    matches: &[PointMatch],
    width: u32,
    height: u32,
    range: &FocalRange,
    robust: Robust,
) -> Result<PnpSolution, PoseError> {
    let (sweep, minima) = focal_sweep(matches, width, height, range)?;
    let options = LmOptions::default().free_focal(true).robust(robust);
    let mut best: Option<PnpSolution> = None;
    let mut first_err = PoseError::NoSolution;
    for i in minima {
        let (_, f, pose) = sweep[i];
        let k = Intrinsics {
            focal_px: f,
            width: width.max(1),
            height: height.max(1),
        };
        match finish(matches, &pose, &k, &options) {
            Ok(s) if range.admits(s.focal_px) => {
                if best.as_ref().is_none_or(|b| s.rms_px < b.rms_px) {
                    best = Some(s);
                }
            }
            Ok(_) => {}
            Err(e) => first_err = e,
        }
    }
    best.ok_or(first_err)
}

/// The sweep of [`solve_pnp_unknown_focal`] without its final LM: the best P3P hypothesis at the
/// best sampled focal length (within one [`FocalRange::step_ratio`] of the least-squares focal
/// length). A start for callers that polish anyway (RANSAC's first solve).
pub fn focal_sweep_start(
    matches: &[PointMatch],
    width: u32,
    height: u32,
    range: &FocalRange,
) -> Result<(ModelToCamera, Real), PoseError> {
    let (sweep, minima) = focal_sweep(matches, width, height, range)?;
    let best = minima
        .first()
        .map(|&i| sweep[i])
        .ok_or(PoseError::NoSolution)?;
    Ok((best.2, best.1))
}

/// The focal sweep: (error, f, pose) of the best P3P hypothesis at each sampled focal length, and
/// the indices of the best two local minima of the error along the sweep.
fn focal_sweep(
    matches: &[PointMatch],
    width: u32,
    height: u32,
    range: &FocalRange,
) -> Result<(Vec<(Real, Real, ModelToCamera)>, Vec<usize>), PoseError> {
    check(matches)?;
    FocalRange::new(range.min_px, range.max_px)?;
    let triplet = spread_triplet(matches);
    let mut sweep: Vec<(Real, Real, ModelToCamera)> = Vec::new();
    for f in range.samples() {
        let k = Intrinsics {
            focal_px: f,
            width: width.max(1),
            height: height.max(1),
        };
        if let Some(&(e, p)) = hypotheses(matches, &k, triplet).first() {
            sweep.push((e, f, p));
        }
    }
    if sweep.is_empty() {
        return Err(PoseError::NoSolution);
    }
    let mut minima: Vec<usize> = (0..sweep.len())
        .filter(|&i| {
            (i == 0 || sweep[i].0 <= sweep[i - 1].0)
                && (i + 1 == sweep.len() || sweep[i].0 <= sweep[i + 1].0)
        })
        .collect();
    minima.sort_by(|&a, &b| sweep[a].0.total_cmp(&sweep[b].0));
    minima.truncate(2);
    Ok((sweep, minima))
}

/// A pixel's bearing for a focal length (helper for callers holding a bare focal length).
pub fn bearing(pixel: &Point2, focal_px: Real, width: u32, height: u32) -> Vector3 {
    let c = Point2::new(width as Real * 0.5, height as Real * 0.5);
    Vector3::new((pixel.x - c.x) / focal_px, (pixel.y - c.y) / focal_px, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Point3, exp_so3, rotation_angle_between};
    use crate::rng::Pcg32;

    fn scene(rng: &mut Pcg32, n: usize, f: Real, planar: bool) -> (ModelToCamera, Vec<PointMatch>) {
        let pose = ModelToCamera {
            rotation: exp_so3(&Vector3::new(rng.normal(), rng.normal(), rng.normal())),
            translation: Vector3::new(
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.5, 0.5),
                rng.uniform(2.5, 6.0),
            ),
        };
        let k = Intrinsics::new(f, 640, 480).unwrap();
        let m = (0..n)
            .map(|_| {
                let x = Point3::new(
                    rng.uniform(-0.5, 0.5),
                    rng.uniform(-0.5, 0.5),
                    if planar { 0.0 } else { rng.uniform(-0.5, 0.5) },
                );
                PointMatch {
                    model_xyz: x,
                    pixel: k.project_unchecked(&pose.apply(&x)),
                }
            })
            .collect();
        (pose, m)
    }

    #[test]
    fn exact_recovery_known_focal_including_planar_and_four_points() {
        let mut rng = Pcg32::new(11, 0);
        let k = Intrinsics::new(800.0, 640, 480).unwrap();
        for trial in 0..200 {
            let (pose, m) = scene(&mut rng, 4 + trial % 8, 800.0, trial % 3 == 0);
            let s = solve_pnp(&m, &k, Robust::None).unwrap();
            assert!(
                rotation_angle_between(&s.pose.rotation, &pose.rotation) < 1e-6,
                "trial {trial}"
            );
            assert!(
                (s.pose.translation - pose.translation).norm() < 1e-6,
                "trial {trial}"
            );
        }
    }

    #[test]
    fn exact_recovery_unknown_focal() {
        let mut rng = Pcg32::new(12, 0);
        let range = FocalRange::for_image(640, 480);
        let mut ok = 0;
        for trial in 0..100 {
            let f = rng.uniform(400.0, 1500.0);
            let (pose, m) = scene(&mut rng, 8, f, false);
            if let Ok(s) = solve_pnp_unknown_focal(&m, 640, 480, &range, Robust::None) {
                if (s.focal_px - f).abs() / f < 1e-6
                    && rotation_angle_between(&s.pose.rotation, &pose.rotation) < 1e-6
                {
                    ok += 1;
                }
            }
            let _ = trial;
        }
        eprintln!("pnp unknown f: exact recovery {ok} / 100");
        assert!(ok >= 97, "exact unknown-f recovery in {ok} of 100");
    }

    #[test]
    fn degenerate_inputs_fail_with_a_type() {
        let k = Intrinsics::new(800.0, 640, 480).unwrap();
        let pm = |x: Real, y: Real, z: Real, u: Real| PointMatch {
            model_xyz: Point3::new(x, y, z),
            pixel: Point2::new(u, 2.0 * u),
        };
        let three = [
            pm(0.0, 0.0, 0.0, 1.0),
            pm(1.0, 0.0, 0.0, 2.0),
            pm(0.0, 1.0, 0.0, 3.0),
        ];
        assert_eq!(
            solve_pnp(&three, &k, Robust::None),
            Err(PoseError::TooFewPoints { got: 3, need: 4 })
        );
        let collinear = [
            pm(0.0, 0.0, 0.0, 1.0),
            pm(1.0, 1.0, 1.0, 2.0),
            pm(2.0, 2.0, 2.0, 3.0),
            pm(3.0, 3.0, 3.0, 4.0),
            pm(-1.0, -1.0, -1.0, 5.0),
        ];
        assert_eq!(
            solve_pnp(&collinear, &k, Robust::None),
            Err(PoseError::Degenerate)
        );
        assert_eq!(
            solve_pnp_unknown_focal(
                &collinear,
                640,
                480,
                &FocalRange::for_image(640, 480),
                Robust::None
            ),
            Err(PoseError::Degenerate)
        );
        let same = [pm(1.0, 1.0, 1.0, 1.0); 5];
        assert_eq!(
            solve_pnp(&same, &k, Robust::None),
            Err(PoseError::Degenerate)
        );
        let mut nan = collinear;
        nan[0].pixel.x = Real::NAN;
        assert_eq!(solve_pnp(&nan, &k, Robust::None), Err(PoseError::NotFinite));
        assert!(FocalRange::new(0.0, 10.0).is_err() && FocalRange::new(20.0, 10.0).is_err());
    }
}
