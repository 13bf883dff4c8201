//! Levenberg–Marquardt on the geometric distance D of Eq. 4 (docs/METHOD.md), points and lines.
//!
//! Residuals, in pixels:
//! - each 3D point X matched to a pixel x: the reprojection `P(X) − x` (2 per point; Eq. 4, first term);
//! - each 3D line (X_a, X_b) matched to an image line `cos θ·u + sin θ·v = ρ` (θ in radians, ρ in
//!   pixels, (u, v) image pixel coordinates with the origin at the image's top-left corner): the signed
//!   perpendicular distances of both projected end points (2 per line; Eq. 4, second term, after
//!   Lowe 1991). Sliding along the line is not penalised.
//!
//! Parameters: a rotation increment ω (so(3), radians) composed on the left of the start rotation,
//! `R = exp(ω)·R₀` ([`crate::geometry::exp_so3`]), the translation t (metres), and, when the focal length
//! is free, `δ = ln(f / f₀)`. The Jacobian is analytic (the left Jacobian of SO(3) makes it exact for
//! any ω, not only at 0) and is checked against central differences in the tests.
//!
//! A robust option replaces each residual block e by `√(2ρ(‖e‖))·e/‖e‖`, so the minimised sum of
//! squares is exactly `Σ 2ρ(‖e‖)` (Huber or Cauchy with a scale in pixels).
//!
//! The optimiser is a hand-written Levenberg–Marquardt on the normal equations (fixed-size 6×6 or
//! 7×7 `JᵀJ`, Cholesky, Marquardt's diagonal scaling; `minimise` below). It replaces the
//! `levenberg-marquardt` crate (rust-cv's MINPACK port) for speed: these problems are tiny (6–7
//! parameters, 8–60 residuals) and solved thousands of times per image, and the crate's pivoted QR
//! on heap-allocated m × n matrices was about 27 % of an unknown-focal-length detection (`perf`,
//! issue #10). `cargo run --release --bin bench_search`, crate then this, in one run on the same
//! machine: LM known f (30 points, Huber) 47.8 → 10.4 µs, LM free f 67.9 → 13.9 µs, PnP known f
//! (6 points) 20.7 → 4.8 µs, PnP unknown f 93.7 → 41.9 µs; RANSAC (300 detections, 3000
//! iterations) known f 61.5 → 18.0 µs per iteration, 46.2 → 13.5 ms per candidate (4 candidates),
//! unknown f 576 → 154 µs per iteration, 64.0 → 18.5 ms per candidate (27 → 25 candidates). The
//! synthetic 1000-trial recovery rates of `search::ransac` did not change (962 known f; 397 / 952 /
//! 897 unknown f).
//!
//! Points at or behind the camera do not make the residual blow up: their depth is clamped at
//! [`MIN_DEPTH_M`] and the outcome counts them ([`LmOutcome::behind_camera`]).
//!
//! Length: about 610 lines of code and its tests after them.

use nalgebra::{SMatrix, SVector};

use super::camera::{Intrinsics, ModelToCamera};
use super::{Matrix3, Point2, Point3, Real, Vector3, det, exp_so3};

/// Depth (metres, camera z) below which a point counts as behind the camera; projections use
/// `max(z, MIN_DEPTH_M)` so that residuals stay finite.
pub const MIN_DEPTH_M: Real = 1e-3;

/// A 3D model point matched to a pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMatch {
    /// The point in model coordinates (metres).
    pub model_xyz: Point3,
    /// Its observed image position (pixels, [`crate::geometry::camera`] convention).
    pub pixel: Point2,
}

/// A 3D model line segment matched to an infinite image line in polar form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineMatch {
    /// First end point, model coordinates (metres).
    pub model_a: Point3,
    /// Second end point, model coordinates (metres).
    pub model_b: Point3,
    /// Normal angle θ of the image line, radians: the line is `cos θ·u + sin θ·v = ρ`.
    pub theta: Real,
    /// Signed distance ρ of the image line from the pixel origin (top-left corner), pixels.
    pub rho: Real,
}

impl LineMatch {
    /// The signed perpendicular distance (pixels) of an image point to the line.
    #[inline]
    pub fn distance(&self, p: &Point2) -> Real {
        det::cos(self.theta) * p.x + det::sin(self.theta) * p.y - self.rho
    }

    /// The polar line through two pixels (θ ∈ (−π, π], ρ may be negative), or `None` if they coincide.
    pub fn polar_through(p: &Point2, q: &Point2) -> Option<(Real, Real)> {
        let d = q - p;
        if !(d.norm() > 0.0) {
            return None;
        }
        let theta = det::atan2(d.x, -d.y); // normal (−d.y, d.x) has angle atan2(d.x, −d.y)
        let rho = det::cos(theta) * p.x + det::sin(theta) * p.y;
        Some((theta, rho))
    }
}

/// A robust loss on the norm of each residual block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Robust {
    /// Plain least squares.
    None,
    /// Huber: quadratic below `scale_px`, linear above.
    Huber {
        /// Transition scale, pixels.
        scale_px: Real,
    },
    /// Cauchy: `ρ(s) = c²/2 · ln(1 + s²/c²)`.
    Cauchy {
        /// Scale c, pixels.
        scale_px: Real,
    },
}

/// Options of [`refine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmOptions {
    /// Optimise the focal length too (as `ln f`). Default: false.
    pub free_focal: bool,
    /// Robust loss. Default: `Robust::None`.
    pub robust: Robust,
    /// Patience: at most `patience · (parameters + 1)` residual evaluations. Default: 50.
    pub patience: usize,
}

impl Default for LmOptions {
    fn default() -> Self {
        Self {
            free_focal: false,
            robust: Robust::None,
            patience: 50,
        }
    }
}

impl LmOptions {
    /// Whether the focal length is optimised. Default: false.
    #[must_use]
    pub fn free_focal(mut self, yes: bool) -> Self {
        self.free_focal = yes;
        self
    }
    /// The robust loss. Default: none.
    #[must_use]
    pub fn robust(mut self, robust: Robust) -> Self {
        self.robust = robust;
        self
    }
    /// The evaluation budget factor. Default: 50.
    #[must_use]
    pub fn patience(mut self, patience: usize) -> Self {
        self.patience = patience;
        self
    }
}

/// Why [`refine`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The step, the cost change or the gradient fell below tolerance (or to machine precision).
    Converged,
    /// The evaluation budget ran out before convergence.
    MaxIterations,
    /// The optimiser met a NaN or infinity; the returned pose is the start.
    Numerical,
    /// Fewer residuals than parameters: the problem is underdetermined; the pose is the start.
    Underdetermined,
    /// The optimiser stopped, but some matched points (or line end points) are behind the camera.
    BehindCamera,
}

/// The result of [`refine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmOutcome {
    /// The refined pose.
    pub pose: ModelToCamera,
    /// The focal length (pixels): the input one unless it was free.
    pub focal_px: Real,
    /// D of Eq. 4 at the result: sum of point reprojection distances plus sum of absolute line
    /// end-point distances, pixels (not squared, not robustified).
    pub cost: Real,
    /// Residual evaluations the optimiser used.
    pub iterations: usize,
    /// Why it stopped.
    pub termination: Termination,
    /// How many matched points and line end points are at depth below [`MIN_DEPTH_M`].
    pub behind_camera: usize,
}

impl LmOutcome {
    /// Converged with everything in front of the camera.
    pub fn was_successful(&self) -> bool {
        self.termination == Termination::Converged
    }
}

/// Minimise Eq. 4 (squared, optionally robustified) over the pose (and f) from `start`.
///
/// `k` gives the image size (principal point at its centre) and the start focal length.
pub fn refine(
    points: &[PointMatch],
    lines: &[LineMatch],
    start: &ModelToCamera,
    k: &Intrinsics,
    options: &LmOptions,
) -> LmOutcome {
    let problem = PoseProblem::new(points, lines, start, k, options);
    let n_params = problem.n_params();
    let n_res = 2 * (points.len() + lines.len());
    let fallback = |termination| {
        let (cost, behind) = d_cost(points, lines, start, k.focal_px, &k.principal());
        LmOutcome {
            pose: *start,
            focal_px: k.focal_px,
            cost,
            iterations: 0,
            termination,
            behind_camera: behind,
        }
    };
    if n_res < n_params {
        return fallback(Termination::Underdetermined);
    }
    // The budget of the MINPACK convention: `patience · (n + 1)` residual evaluations.
    let budget = options.patience.max(1) * (n_params + 1);
    let (x, evaluations, termination) = if options.free_focal {
        minimise::<7>(&problem, budget)
    } else {
        minimise::<6>(&problem, budget)
    };
    let (pose, focal_px) = problem.pose_at(&x);
    if termination == Termination::Numerical
        || !focal_px.is_finite()
        || !pose.translation.iter().all(|x| x.is_finite())
    {
        return fallback(Termination::Numerical);
    }
    let (cost, behind) = d_cost(points, lines, &pose, focal_px, &k.principal());
    let termination = if behind > 0 {
        Termination::BehindCamera
    } else {
        termination
    };
    LmOutcome {
        pose,
        focal_px,
        cost,
        iterations: evaluations,
        termination,
        behind_camera: behind,
    }
}

/// Relative decrease of the cost `F = ½‖r‖²` below which an accepted step ends the minimisation:
/// MINPACK's default ftol (√ε), as the crate used. Tighter (1e-10, with a step tolerance of 1e-12)
/// lost pose AP with the focal length free (validation batch 2, f unknown: sym AP@0.1 0.333 → 0.153;
/// with these 0.335): where f is barely observable (examples/focal_observability.rs) the cost is
/// nearly flat along the focal length and a long minimisation drifts along it, away from the sweep's
/// start, on noise.
const COST_TOL: Real = 1.49012e-8;
/// Relative step length (against `‖x‖`) below which the minimisation ends (MINPACK's default xtol).
const STEP_TOL: Real = 1.49012e-8;
/// Largest cosine between the residual vector and a Jacobian column at a minimum (MINPACK's gtol).
const GRADIENT_TOL: Real = 1e-12;
/// Cost (½ Σ r², pixels²) below which the residuals count as zero.
const ZERO_COST: Real = 1e-26;
/// Damping above which no step can reduce the cost any more: the minimum to working precision.
const MAX_DAMPING: Real = 1e32;

/// The normal equations `JᵀJ`, `Jᵀr` and the cost `½‖r‖²` at `x` (only the cost if not `want_jacobian`).
fn normal_equations<const N: usize>(
    problem: &PoseProblem<'_>,
    x: &Params,
    want_jacobian: bool,
) -> (SMatrix<Real, N, N>, SVector<Real, N>, Real) {
    let mut jtj = SMatrix::<Real, N, N>::zeros();
    let mut jtr = SVector::<Real, N>::zeros();
    let mut cost = 0.0;
    problem.rows(x, want_jacobian, |r, j| {
        cost += 0.5 * r * r;
        if want_jacobian {
            for a in 0..N {
                jtr[a] += j[a] * r;
                for b in a..N {
                    jtj[(a, b)] += j[a] * j[b];
                }
            }
        }
    });
    for a in 0..N {
        for b in 0..a {
            jtj[(a, b)] = jtj[(b, a)];
        }
    }
    (jtj, jtr, cost)
}

/// Levenberg–Marquardt on the normal equations over the first `N` parameters of `problem`
/// (6: ω, t; 7: ω, t, δ), with Marquardt's scaling: the step h solves `(JᵀJ + λ·D)·h = −Jᵀr`,
/// D the running maximum of diag(JᵀJ) (MINPACK's choice, so that the damping is invariant to the
/// parameters' units). Steps are accepted when the cost decreases; λ then shrinks by the gain ratio
/// ρ (actual / predicted decrease) as `max(1/3, 1 − (2ρ − 1)³)`, and grows by ν = 2, 4, 8, … on
/// rejection (Madsen, Nielsen & Tingleff, *Methods for non-linear least squares problems*, 2004,
/// §3.2). Returns the parameters, the residual evaluations used and why it stopped.
fn minimise<const N: usize>(
    problem: &PoseProblem<'_>,
    budget: usize,
) -> (Params, usize, Termination) {
    let mut x = problem.start_params();
    let (mut jtj, mut jtr, mut cost) = normal_equations::<N>(problem, &x, true);
    let mut evaluations = 1;
    if !cost.is_finite() || !jtj.iter().chain(jtr.iter()).all(|v| v.is_finite()) {
        return (x, evaluations, Termination::Numerical);
    }
    let mut scale =
        SVector::<Real, N>::from_fn(|i, _| if jtj[(i, i)] > 0.0 { jtj[(i, i)] } else { 1.0 });
    let mut lambda: Real = 1e-3;
    let mut nu: Real = 2.0;
    loop {
        if cost <= ZERO_COST {
            return (x, evaluations, Termination::Converged);
        }
        // The gradient criterion: every Jacobian column (nearly) orthogonal to the residuals.
        let gradient_cosine = (0..N)
            .map(|i| {
                if jtj[(i, i)] > 0.0 {
                    jtr[i].abs() / (jtj[(i, i)] * 2.0 * cost).sqrt()
                } else {
                    0.0
                }
            })
            .fold(0.0, Real::max);
        if gradient_cosine <= GRADIENT_TOL {
            return (x, evaluations, Termination::Converged);
        }
        // Find an accepted step, raising λ on each rejection.
        loop {
            if evaluations >= budget {
                return (x, evaluations, Termination::MaxIterations);
            }
            if lambda > MAX_DAMPING {
                return (x, evaluations, Termination::Converged);
            }
            let mut damped = jtj;
            for i in 0..N {
                damped[(i, i)] += lambda * scale[i];
            }
            let Some(h) = damped.cholesky().map(|c| c.solve(&(-jtr))) else {
                lambda *= nu;
                nu *= 2.0;
                continue;
            };
            let x_norm = (0..N).map(|i| x[i] * x[i]).sum::<Real>().sqrt();
            let small_step = h.norm() <= STEP_TOL * (x_norm + STEP_TOL);
            let mut trial = x;
            for i in 0..N {
                trial[i] += h[i];
            }
            let (t_jtj, t_jtr, t_cost) = normal_equations::<N>(problem, &trial, true);
            evaluations += 1;
            // The decrease the damped linear model predicts: ½·hᵀ(λ·D·h − Jᵀr).
            let predicted = 0.5
                * (0..N)
                    .map(|i| h[i] * (lambda * scale[i] * h[i] - jtr[i]))
                    .sum::<Real>();
            let finite =
                t_cost.is_finite() && t_jtj.iter().chain(t_jtr.iter()).all(|v| v.is_finite());
            let actual = cost - t_cost;
            if finite && actual > 0.0 && predicted > 0.0 {
                let rho = actual / predicted;
                let d = 2.0 * rho - 1.0; // cubed by hand: `powi` is not specified bit-exactly across targets
                lambda *= Real::max(1.0 / 3.0, 1.0 - d * d * d);
                nu = 2.0;
                let relative = actual / cost;
                x = trial;
                jtj = t_jtj;
                jtr = t_jtr;
                cost = t_cost;
                for i in 0..N {
                    scale[i] = scale[i].max(jtj[(i, i)]);
                }
                if relative <= COST_TOL || small_step {
                    return (x, evaluations, Termination::Converged);
                }
                break;
            }
            if small_step {
                // Not even a negligible step lowers the cost: the minimum to working precision.
                return (x, evaluations, Termination::Converged);
            }
            lambda *= nu;
            nu *= 2.0;
        }
    }
}

/// D of Eq. 4 (pixels) at a pose, and how many matched points / line end points are behind the
/// camera (their depth is clamped at [`MIN_DEPTH_M`] in the sum).
pub fn d_cost(
    points: &[PointMatch],
    lines: &[LineMatch],
    pose: &ModelToCamera,
    focal_px: Real,
    principal: &Point2,
) -> (Real, usize) {
    let mut cost = 0.0;
    let mut behind = 0;
    for p in points {
        let xc = pose.apply(&p.model_xyz);
        if xc.z < MIN_DEPTH_M {
            behind += 1;
        }
        cost += (project_clamped(&xc, focal_px, principal) - p.pixel).norm();
    }
    for l in lines {
        for x in [l.model_a, l.model_b] {
            let xc = pose.apply(&x);
            if xc.z < MIN_DEPTH_M {
                behind += 1;
            }
            cost += l.distance(&project_clamped(&xc, focal_px, principal)).abs();
        }
    }
    (cost, behind)
}

#[inline]
fn project_clamped(xc: &Point3, f: Real, c: &Point2) -> Point2 {
    let z = xc.z.max(MIN_DEPTH_M);
    Point2::new(f * xc.x / z + c.x, f * xc.y / z + c.y)
}

#[inline]
fn skew(v: &Vector3) -> Matrix3 {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The left Jacobian of SO(3): `exp(ω + δ) ≈ exp(J_l(ω)·δ)·exp(ω)`.
fn left_jacobian(w: &Vector3) -> Matrix3 {
    let theta = w.norm();
    let k = skew(w);
    if theta < 1e-6 {
        return Matrix3::identity() + k * 0.5 + k * k * (1.0 / 6.0);
    }
    let t2 = theta * theta;
    Matrix3::identity()
        + k * ((1.0 - det::cos(theta)) / t2)
        + k * k * ((theta - det::sin(theta)) / (t2 * theta))
}

/// The robust weight w(s) with `w(s)·s = √(2ρ(s))`, and its derivative dw/ds.
fn robust_weight(robust: Robust, s: Real) -> (Real, Real) {
    match robust {
        Robust::None => (1.0, 0.0),
        Robust::Huber { scale_px: k } => {
            if s <= k || !(k > 0.0) {
                (1.0, 0.0)
            } else {
                let g = (2.0 * k * s - k * k).sqrt();
                (g / s, (k * s / g - g) / (s * s))
            }
        }
        Robust::Cauchy { scale_px: c } => {
            if !(c > 0.0) || s < 1e-9 * c {
                return (1.0, 0.0);
            }
            let r = s * s / (c * c);
            let g = (c * c * det::ln(1.0 + r)).sqrt();
            if !(g > 0.0) {
                return (1.0, 0.0);
            }
            let dg = s / ((1.0 + r) * g);
            (g / s, (dg * s - g) / (s * s))
        }
    }
}

/// The parameters (ω, t, δ) as one array; δ (entry 6) is ignored when the focal length is fixed.
pub(crate) type Params = [Real; 7];

/// Eq. 4 as a least-squares problem: residuals and their analytic Jacobian at parameters x.
pub(crate) struct PoseProblem<'a> {
    points: &'a [PointMatch],
    lines: &'a [LineMatch],
    r0: Matrix3,
    t0: Vector3,
    f0: Real,
    principal: Point2,
    robust: Robust,
    free_focal: bool,
}

impl<'a> PoseProblem<'a> {
    pub(crate) fn new(
        points: &'a [PointMatch],
        lines: &'a [LineMatch],
        start: &ModelToCamera,
        k: &Intrinsics,
        options: &LmOptions,
    ) -> Self {
        Self {
            points,
            lines,
            r0: start.rotation,
            t0: start.translation,
            f0: k.focal_px,
            principal: k.principal(),
            robust: options.robust,
            free_focal: options.free_focal,
        }
    }

    /// 7 with a free focal length, else 6.
    pub(crate) fn n_params(&self) -> usize {
        if self.free_focal { 7 } else { 6 }
    }

    /// The parameters of the start: ω = 0, t = t₀, δ = 0.
    pub(crate) fn start_params(&self) -> Params {
        [0.0, 0.0, 0.0, self.t0.x, self.t0.y, self.t0.z, 0.0]
    }

    /// The pose and focal length that parameters x stand for.
    pub(crate) fn pose_at(&self, x: &Params) -> (ModelToCamera, Real) {
        let rotation = exp_so3(&Vector3::new(x[0], x[1], x[2])) * self.r0;
        let translation = Vector3::new(x[3], x[4], x[5]);
        let f = if self.free_focal {
            self.f0 * det::exp(x[6])
        } else {
            self.f0
        };
        (
            ModelToCamera {
                rotation,
                translation,
            },
            f,
        )
    }

    /// Visit each residual at x, robustified block by block, with its Jacobian row (∂/∂ω, ∂/∂t,
    /// ∂/∂δ; all zero unless `want_jacobian`; entry 6 is meaningful only with a free focal length):
    /// two rows per point, then two per line.
    #[inline]
    pub(crate) fn rows(
        &self,
        x: &Params,
        want_jacobian: bool,
        mut visit: impl FnMut(Real, &[Real; 7]),
    ) {
        let (pose, f) = self.pose_at(x);
        let jl = left_jacobian(&Vector3::new(x[0], x[1], x[2]));
        let n = self.n_params();
        let c = self.principal;
        // Projection of a model point and its 2×n Jacobian.
        let project = |x: &Point3| -> (Point2, [[Real; 7]; 2]) {
            let rx = pose.rotation * x.coords;
            let xc = rx + pose.translation;
            let clamped = xc.z < MIN_DEPTH_M;
            let z = xc.z.max(MIN_DEPTH_M);
            let p = Point2::new(f * xc.x / z + c.x, f * xc.y / z + c.y);
            let mut j = [[0.0; 7]; 2];
            if want_jacobian {
                // d(proj)/d(Xc)
                let dz = if clamped {
                    (0.0, 0.0)
                } else {
                    (-f * xc.x / (z * z), -f * xc.y / (z * z))
                };
                let dp = [[f / z, 0.0, dz.0], [0.0, f / z, dz.1]];
                // d(Xc)/dω = −[R X]× J_l(ω); d(Xc)/dt = I.
                let dw = -skew(&rx) * jl;
                for row in 0..2 {
                    for col in 0..3 {
                        j[row][col] = dp[row][0] * dw[(0, col)]
                            + dp[row][1] * dw[(1, col)]
                            + dp[row][2] * dw[(2, col)];
                        j[row][3 + col] = dp[row][col];
                    }
                    // d(proj)/dδ with f = f₀·e^δ.
                    j[row][6] = if row == 0 { f * xc.x / z } else { f * xc.y / z };
                }
            }
            (p, j)
        };
        for pm in self.points {
            // Eq. 4, first term.
            let (p, j) = project(&pm.model_xyz);
            let e = [p.x - pm.pixel.x, p.y - pm.pixel.y];
            let s = (e[0] * e[0] + e[1] * e[1]).sqrt();
            let (w, dw) = robust_weight(self.robust, s);
            let mut jr = [[0.0; 7]; 2];
            if want_jacobian {
                for col in 0..n {
                    let ds = if s > 0.0 {
                        (e[0] * j[0][col] + e[1] * j[1][col]) / s
                    } else {
                        0.0
                    };
                    jr[0][col] = w * j[0][col] + e[0] * dw * ds;
                    jr[1][col] = w * j[1][col] + e[1] * dw * ds;
                }
            }
            visit(w * e[0], &jr[0]);
            visit(w * e[1], &jr[1]);
        }
        for lm in self.lines {
            // Eq. 4, second term: both end points.
            let (ct, st) = (det::cos(lm.theta), det::sin(lm.theta));
            for x in [lm.model_a, lm.model_b] {
                let (p, j) = project(&x);
                let e = ct * p.x + st * p.y - lm.rho;
                let s = e.abs();
                let (w, dw) = robust_weight(self.robust, s);
                let mut jr = [0.0; 7];
                if want_jacobian {
                    for col in 0..n {
                        let de = ct * j[0][col] + st * j[1][col];
                        jr[col] = w * de + e * dw * e.signum() * de;
                    }
                }
                visit(w * e, &jr);
            }
        }
    }

    /// The residual vector and (optionally) the m × n Jacobian at x, for the tests.
    #[cfg(test)]
    fn evaluate(
        &self,
        x: &Params,
        want_jacobian: bool,
    ) -> (nalgebra::DVector<Real>, Option<nalgebra::DMatrix<Real>>) {
        let n = self.n_params();
        let m = 2 * (self.points.len() + self.lines.len());
        let mut r = nalgebra::DVector::zeros(m);
        let mut jac = nalgebra::DMatrix::zeros(m, n);
        let mut row = 0;
        self.rows(x, want_jacobian, |ri, j| {
            r[row] = ri;
            for col in 0..n {
                jac[(row, col)] = j[col];
            }
            row += 1;
        });
        (r, want_jacobian.then_some(jac))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation_angle_between;
    use crate::rng::Pcg32;

    fn k() -> Intrinsics {
        Intrinsics::new(800.0, 640, 480).unwrap()
    }

    fn truth() -> ModelToCamera {
        ModelToCamera {
            rotation: exp_so3(&Vector3::new(0.3, -0.5, 0.2)),
            translation: Vector3::new(0.1, -0.2, 4.0),
        }
    }

    fn random_points(rng: &mut Pcg32, n: usize) -> Vec<Point3> {
        (0..n)
            .map(|_| {
                Point3::new(
                    rng.uniform(-0.5, 0.5),
                    rng.uniform(-0.5, 0.5),
                    rng.uniform(-0.5, 0.5),
                )
            })
            .collect()
    }

    fn project(pose: &ModelToCamera, f: Real, x: &Point3) -> Point2 {
        project_clamped(&pose.apply(x), f, &k().principal())
    }

    fn line_match(pose: &ModelToCamera, f: Real, a: Point3, b: Point3, slide: Real) -> LineMatch {
        // The image line through the projections, and end points slid along the 3D line so that the
        // matched segment is not the projected one (Eq. 4 must not care).
        let (pa, pb) = (project(pose, f, &a), project(pose, f, &b));
        let (theta, rho) = LineMatch::polar_through(&pa, &pb).unwrap();
        let d = b - a;
        LineMatch {
            model_a: a - d * slide,
            model_b: b + d * slide,
            theta,
            rho,
        }
    }

    fn perturbed(p: &ModelToCamera, rot: Real, trans: Real) -> ModelToCamera {
        ModelToCamera {
            rotation: exp_so3(&Vector3::new(rot, -rot * 0.7, rot * 0.4)) * p.rotation,
            translation: p.translation + Vector3::new(trans, -trans * 0.5, trans * 2.0),
        }
    }

    fn close(a: &ModelToCamera, b: &ModelToCamera, tol: Real) -> bool {
        rotation_angle_between(&a.rotation, &b.rotation) < tol
            && (a.translation - b.translation).norm() / b.translation.norm() < tol
    }

    #[test]
    fn analytic_jacobian_matches_central_differences() {
        let mut rng = Pcg32::new(3, 3);
        let pose = truth();
        let pts: Vec<PointMatch> = random_points(&mut rng, 6)
            .into_iter()
            .map(|x| PointMatch {
                model_xyz: x,
                pixel: project(&pose, 800.0, &x)
                    + Point2::new(rng.uniform(-9.0, 9.0), rng.uniform(-9.0, 9.0)).coords,
            })
            .collect();
        let lines = vec![
            LineMatch {
                model_a: Point3::new(-0.5, 0.0, 0.0),
                model_b: Point3::new(0.5, 0.1, 0.0),
                theta: 0.4,
                rho: 300.0,
            },
            LineMatch {
                model_a: Point3::new(0.0, -0.5, 0.2),
                model_b: Point3::new(0.1, 0.5, 0.3),
                theta: 2.0,
                rho: -50.0,
            },
        ];
        let start = perturbed(&pose, 0.05, 0.1);
        for robust in [
            Robust::None,
            Robust::Huber { scale_px: 2.0 },
            Robust::Cauchy { scale_px: 3.0 },
        ] {
            for free_focal in [false, true] {
                let opts = LmOptions::default().free_focal(free_focal).robust(robust);
                let prob = PoseProblem::new(&pts, &lines, &start, &k(), &opts);
                // A non-zero ω and δ, so the left Jacobian and the focal chain rule are exercised.
                let mut x = prob.start_params();
                x[0] = 0.2;
                x[1] = -0.1;
                x[2] = 0.3;
                if free_focal {
                    x[6] = 0.1;
                }
                let (_, j) = prob.evaluate(&x, true);
                let j = j.unwrap();
                for col in 0..prob.n_params() {
                    let h = 1e-6;
                    let mut xp = x;
                    xp[col] += h;
                    let rp = prob.evaluate(&xp, false).0;
                    let mut xm = x;
                    xm[col] -= h;
                    let rm = prob.evaluate(&xm, false).0;
                    let num = (rp - rm) / (2.0 * h);
                    let ana = j.column(col);
                    let err = (&num - ana).norm() / ana.norm().max(1e-3);
                    assert!(
                        err < 1e-6,
                        "{robust:?} free_focal={free_focal} column {col}: relative error {err}"
                    );
                }
            }
        }
    }

    #[test]
    fn points_only_converges_from_a_perturbed_start() {
        let mut rng = Pcg32::new(5, 5);
        let pose = truth();
        let pts: Vec<PointMatch> = random_points(&mut rng, 8)
            .into_iter()
            .map(|x| PointMatch {
                model_xyz: x,
                pixel: project(&pose, 800.0, &x),
            })
            .collect();
        let out = refine(
            &pts,
            &[],
            &perturbed(&pose, 0.1, 0.2),
            &k(),
            &LmOptions::default(),
        );
        assert!(out.was_successful(), "{out:?}");
        assert!(close(&out.pose, &pose, 1e-8), "{out:?}");
        assert!(out.cost < 1e-6);
    }

    #[test]
    fn free_focal_converges_with_points() {
        let mut rng = Pcg32::new(6, 6);
        let pose = truth();
        let f_true = 950.0;
        let pts: Vec<PointMatch> = random_points(&mut rng, 10)
            .into_iter()
            .map(|x| PointMatch {
                model_xyz: x,
                pixel: project(&pose, f_true, &x),
            })
            .collect();
        let out = refine(
            &pts,
            &[],
            &perturbed(&pose, 0.03, 0.1),
            &k(),
            &LmOptions::default().free_focal(true),
        );
        assert!(out.was_successful(), "{out:?}");
        assert!((out.focal_px - f_true).abs() < 1e-4, "{out:?}");
        assert!(close(&out.pose, &pose, 1e-7));
    }

    #[test]
    fn lines_only_converges_from_a_perturbed_start() {
        let pose = truth();
        // Six edges of a box, in three directions: no two image lines need be parallel.
        let c = [
            (Point3::new(-0.5, -0.5, -0.5), Point3::new(0.5, -0.5, -0.5)),
            (Point3::new(-0.5, 0.5, 0.5), Point3::new(0.5, 0.5, 0.5)),
            (Point3::new(-0.5, -0.5, -0.5), Point3::new(-0.5, 0.5, -0.5)),
            (Point3::new(0.5, -0.5, 0.5), Point3::new(0.5, 0.5, 0.5)),
            (Point3::new(-0.5, -0.5, -0.5), Point3::new(-0.5, -0.5, 0.5)),
            (Point3::new(0.5, 0.5, -0.5), Point3::new(0.5, 0.5, 0.5)),
        ];
        let lines: Vec<LineMatch> = c
            .iter()
            .map(|&(a, b)| line_match(&pose, 800.0, a, b, 0.2))
            .collect();
        let out = refine(
            &[],
            &lines,
            &perturbed(&pose, 0.05, 0.1),
            &k(),
            &LmOptions::default(),
        );
        assert!(out.was_successful(), "{out:?}");
        assert!(close(&out.pose, &pose, 1e-7), "{out:?}");
        // Three non-parallel lines and one point.
        let one = [PointMatch {
            model_xyz: Point3::new(0.5, -0.5, -0.5),
            pixel: project(&pose, 800.0, &Point3::new(0.5, -0.5, -0.5)),
        }];
        let three = [lines[0], lines[2], lines[4]];
        let out = refine(
            &one,
            &three,
            &perturbed(&pose, 0.03, 0.05),
            &k(),
            &LmOptions::default(),
        );
        assert!(out.was_successful(), "{out:?}");
        assert!(close(&out.pose, &pose, 1e-6), "{out:?}");
    }

    #[test]
    fn mixed_points_and_lines_with_noise_and_huber() {
        let mut rng = Pcg32::new(8, 8);
        let pose = truth();
        let mut pts: Vec<PointMatch> = random_points(&mut rng, 12)
            .into_iter()
            .map(|x| PointMatch {
                model_xyz: x,
                pixel: project(&pose, 800.0, &x)
                    + Vector3::new(rng.normal(), rng.normal(), 0.0).xy() * 0.5,
            })
            .collect();
        pts[0].pixel += nalgebra::Vector2::new(60.0, -40.0); // one gross outlier
        let lines = vec![
            line_match(
                &pose,
                800.0,
                Point3::new(-0.5, -0.5, -0.5),
                Point3::new(0.5, -0.5, -0.5),
                0.0,
            ),
            line_match(
                &pose,
                800.0,
                Point3::new(-0.5, -0.5, -0.5),
                Point3::new(-0.5, 0.5, -0.5),
                0.1,
            ),
        ];
        let opts = LmOptions::default().robust(Robust::Huber { scale_px: 2.0 });
        let out = refine(&pts, &lines, &perturbed(&pose, 0.1, 0.3), &k(), &opts);
        assert!(out.was_successful(), "{out:?}");
        assert!(close(&out.pose, &pose, 1e-2), "{out:?}");
        let plain = refine(
            &pts,
            &lines,
            &perturbed(&pose, 0.1, 0.3),
            &k(),
            &LmOptions::default(),
        );
        let err = |o: &LmOutcome| rotation_angle_between(&o.pose.rotation, &pose.rotation);
        assert!(
            err(&out) < err(&plain),
            "Huber must resist the outlier better: {} vs {}",
            err(&out),
            err(&plain)
        );
    }

    #[test]
    fn start_behind_the_camera_stays_finite_and_says_so() {
        let mut rng = Pcg32::new(9, 9);
        let pose = truth();
        let pts: Vec<PointMatch> = random_points(&mut rng, 8)
            .into_iter()
            .map(|x| PointMatch {
                model_xyz: x,
                pixel: project(&pose, 800.0, &x),
            })
            .collect();
        let behind = ModelToCamera {
            rotation: pose.rotation,
            translation: Vector3::new(0.0, 0.0, -3.0),
        };
        let out = refine(&pts, &[], &behind, &k(), &LmOptions::default());
        assert!(out.cost.is_finite() && out.pose.translation.iter().all(|x| x.is_finite()));
        if out.behind_camera > 0 {
            assert_eq!(out.termination, Termination::BehindCamera);
            assert!(!out.was_successful());
        }
        let (c, b) = d_cost(&pts, &[], &behind, 800.0, &k().principal());
        assert!(c.is_finite() && b == 8);
    }

    #[test]
    fn too_few_residuals_is_underdetermined() {
        let p = [PointMatch {
            model_xyz: Point3::origin(),
            pixel: Point2::new(1.0, 2.0),
        }; 2];
        let out = refine(&p, &[], &truth(), &k(), &LmOptions::default());
        assert_eq!(out.termination, Termination::Underdetermined);
    }
}
