//! P3P: the up-to-four camera poses that put three model points on three viewing rays.
//!
//! The method is Lambda Twist (Persson & Nordberg, "Lambda Twist: An Accurate Fast Robust
//! Perspective Three Point (P3P) Solver", ECCV 2018): the three distance constraints
//! `λᵢ² + λⱼ² − 2 cᵢⱼ λᵢ λⱼ = aᵢⱼ` (λ the depths along unit bearings yᵢ, `cᵢⱼ = yᵢ·yⱼ`,
//! `aᵢⱼ = ‖Xᵢ − Xⱼ‖²`) are combined into two homogeneous conics D1, D2; a root γ of the cubic
//! `det(D1 + γ D2) = 0` makes `D0 = D1 + γ D2` a degenerate conic, i.e. a pair of planes through the
//! origin, and each plane meets D1 in at most two rays. A few Gauss–Newton steps polish the depths
//! and the pose follows from the three camera-frame points.
//!
//! Written here rather than taken from the `lambda-twist` crate because that crate (0.7, 2020)
//! pulls `cv-core` 0.15 with a second, older nalgebra, and calls the platform's `cbrt`/`acos`, which
//! may differ in the last bit between native and wasm32. Unlike the paper, the cubic's coefficients
//! are obtained from four 3×3 determinants and every real root is tried (then duplicates removed),
//! which costs a little speed and spares a delicate closed form.

use super::{Matrix3, Point3, Real, Vector3, camera::ModelToCamera, det};

/// The real roots of `c3·x³ + c2·x² + c1·x + c0`, each polished by two Newton steps.
///
/// Falls back to the quadratic (or linear) case when the leading coefficient is negligible.
pub(crate) fn real_cubic_roots(c3: Real, c2: Real, c1: Real, c0: Real) -> Vec<Real> {
    let scale = c3.abs().max(c2.abs()).max(c1.abs()).max(c0.abs());
    if !(scale > 0.0) || !scale.is_finite() {
        return Vec::new();
    }
    let mut roots = Vec::with_capacity(3);
    if c3.abs() <= 1e-12 * scale {
        // Quadratic c2 x² + c1 x + c0.
        if c2.abs() <= 1e-12 * scale {
            if c1 != 0.0 {
                roots.push(-c0 / c1);
            }
        } else {
            let disc = c1 * c1 - 4.0 * c2 * c0;
            if disc >= 0.0 {
                let q = -0.5 * (c1 + c1.signum() * disc.sqrt());
                roots.push(q / c2);
                if q != 0.0 {
                    roots.push(c0 / q);
                }
            }
        }
    } else {
        // Depressed cubic t³ + p t + q with x = t − b/3.
        let (b, c, d) = (c2 / c3, c1 / c3, c0 / c3);
        let p = c - b * b / 3.0;
        let q = 2.0 * b * b * b / 27.0 - b * c / 3.0 + d;
        let disc = q * q / 4.0 + p * p * p / 27.0;
        let shift = -b / 3.0;
        if disc > 0.0 {
            let s = disc.sqrt();
            let t = libm::cbrt(-q / 2.0 + s) + libm::cbrt(-q / 2.0 - s);
            roots.push(t + shift);
        } else if p == 0.0 {
            roots.push(shift);
        } else {
            // Three real roots (trigonometric form).
            let m = 2.0 * (-p / 3.0).sqrt();
            let arg = (3.0 * q / (p * m)).clamp(-1.0, 1.0);
            let phi = det::acos(arg) / 3.0;
            for k in 0..3 {
                roots
                    .push(m * det::cos(phi - 2.0 * std::f64::consts::PI * k as Real / 3.0) + shift);
            }
        }
    }
    for r in roots.iter_mut() {
        for _ in 0..2 {
            let f = ((c3 * *r + c2) * *r + c1) * *r + c0;
            let df = (3.0 * c3 * *r + 2.0 * c2) * *r + c1;
            if df != 0.0 && df.is_finite() {
                let next = *r - f / df;
                if next.is_finite() {
                    *r = next;
                }
            }
        }
    }
    roots.retain(|r| r.is_finite());
    roots
}

/// The poses (model to camera) that put each model point `world[i]` on the ray `bearings[i]`
/// (camera frame, any positive length) in front of the camera. Up to four; empty when there is
/// none (or the input is degenerate: coincident or collinear points, parallel rays).
pub fn p3p(world: &[Point3; 3], bearings: &[Vector3; 3]) -> Vec<ModelToCamera> {
    let mut y = [Vector3::zeros(); 3];
    for i in 0..3 {
        let n = bearings[i].norm();
        if !(n > 0.0) || !n.is_finite() {
            return Vec::new();
        }
        y[i] = bearings[i] / n;
    }
    let (c12, c13, c23) = (y[0].dot(&y[1]), y[0].dot(&y[2]), y[1].dot(&y[2]));
    let a12 = (world[0] - world[1]).norm_squared();
    let a13 = (world[0] - world[2]).norm_squared();
    let a23 = (world[1] - world[2]).norm_squared();
    let area2 = (world[1] - world[0])
        .cross(&(world[2] - world[0]))
        .norm_squared();
    let amax = a12.max(a13).max(a23);
    if !(amax > 0.0) || area2 <= 1e-18 * amax * amax || !area2.is_finite() {
        return Vec::new();
    }
    // Λᵀ Mᵢⱼ Λ = aᵢⱼ.
    let m12 = Matrix3::new(1.0, -c12, 0.0, -c12, 1.0, 0.0, 0.0, 0.0, 0.0);
    let m13 = Matrix3::new(1.0, 0.0, -c13, 0.0, 0.0, 0.0, -c13, 0.0, 1.0);
    let m23 = Matrix3::new(0.0, 0.0, 0.0, 0.0, 1.0, -c23, 0.0, -c23, 1.0);
    // Homogeneous conics: Λᵀ D Λ = 0 on every solution.
    let d1 = m12 * a23 - m23 * a12;
    let d2 = m13 * a23 - m23 * a13;
    let k0 = d1.determinant();
    let k3 = d2.determinant();
    let plus = (d1 + d2).determinant();
    let minus = (d1 - d2).determinant();
    let k2 = 0.5 * (plus + minus) - k0;
    let k1 = 0.5 * (plus - minus) - k3;
    let msum = m12 + m13 + m23;
    let asum = a12 + a13 + a23;

    let mut depths: Vec<Vector3> = Vec::with_capacity(4);
    for gamma in real_cubic_roots(k3, k2, k1, k0) {
        let d0 = d1 + d2 * gamma;
        let eig = nalgebra::SymmetricEigen::new(d0);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&i, &j| {
            eig.eigenvalues[i]
                .abs()
                .total_cmp(&eig.eigenvalues[j].abs())
        });
        let (sa, sb) = (eig.eigenvalues[order[2]], eig.eigenvalues[order[1]]);
        if !(sa * sb < 0.0) {
            continue;
        }
        let ea: Vector3 = eig.eigenvectors.column(order[2]).into_owned();
        let eb: Vector3 = eig.eigenvectors.column(order[1]).into_owned();
        for sign in [1.0, -1.0] {
            let n = ea * sa.abs().sqrt() + eb * (sign * sb.abs().sqrt());
            for lambda in rays_in_plane(&n, &d1, &d2) {
                let q = lambda.dot(&(msum * lambda));
                if !(q > 0.0) {
                    continue;
                }
                let mut l = lambda * (asum / q).sqrt();
                if l.x < 0.0 && l.y < 0.0 && l.z < 0.0 {
                    l = -l;
                }
                if !(l.x > 0.0 && l.y > 0.0 && l.z > 0.0) {
                    continue;
                }
                let l = refine_depths(l, [c12, c13, c23], [a12, a13, a23]);
                let residual = depth_residuals(&l, [c12, c13, c23], [a12, a13, a23])
                    .abs()
                    .max();
                if !(residual <= 1e-6 * amax && l.x > 0.0 && l.y > 0.0 && l.z > 0.0) {
                    continue;
                }
                if depths.iter().all(|d| (d - l).norm() > 1e-9 * l.norm()) {
                    depths.push(l);
                }
            }
        }
    }
    depths
        .iter()
        .filter_map(|l| {
            let cam = [
                Point3::from(y[0] * l.x),
                Point3::from(y[1] * l.y),
                Point3::from(y[2] * l.z),
            ];
            pose_from_three(world, &cam)
        })
        .collect()
}

/// The (up to two) rays Λ in the plane `n·Λ = 0` with `Λᵀ D Λ = 0`, D the better conditioned of
/// D1 and D2 restricted to the plane.
fn rays_in_plane(n: &Vector3, d1: &Matrix3, d2: &Matrix3) -> Vec<Vector3> {
    let nn = n.norm();
    if !(nn > 0.0) {
        return Vec::new();
    }
    let n = n / nn;
    // A basis (u, v) of the plane.
    let axis = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        Vector3::x()
    } else if n.y.abs() <= n.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let u = n.cross(&axis).normalize();
    let v = n.cross(&u);
    let quad = |d: &Matrix3| (u.dot(&(d * u)), u.dot(&(d * v)), v.dot(&(d * v)));
    let (q1, q2) = (quad(d1), quad(d2));
    let size = |q: (Real, Real, Real)| q.0.abs().max(q.1.abs()).max(q.2.abs());
    let (a, b, c) = if size(q1) >= size(q2) { q1 } else { q2 };
    // a α² + 2 b α β + c β² = 0.
    let disc = b * b - a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    let s = disc.sqrt();
    let mut out = Vec::with_capacity(2);
    if a.abs() >= c.abs() {
        if a == 0.0 {
            return out;
        }
        // α/β = (−b ± s)/a.
        for t in [(-b + s) / a, (-b - s) / a] {
            out.push(u * t + v);
        }
    } else {
        for t in [(-b + s) / c, (-b - s) / c] {
            out.push(u + v * t);
        }
    }
    out
}

/// The three P3P constraints `λᵢ² + λⱼ² − 2 cᵢⱼ λᵢ λⱼ − aᵢⱼ` for (i, j) = (1,2), (1,3), (2,3).
fn depth_residuals(l: &Vector3, c: [Real; 3], a: [Real; 3]) -> Vector3 {
    Vector3::new(
        l.x * l.x + l.y * l.y - 2.0 * c[0] * l.x * l.y - a[0],
        l.x * l.x + l.z * l.z - 2.0 * c[1] * l.x * l.z - a[1],
        l.y * l.y + l.z * l.z - 2.0 * c[2] * l.y * l.z - a[2],
    )
}

/// Gauss–Newton on the three depth constraints (Lambda Twist, Sec. 3.5), at most five steps.
fn refine_depths(mut l: Vector3, c: [Real; 3], a: [Real; 3]) -> Vector3 {
    for _ in 0..5 {
        let r = depth_residuals(&l, c, a);
        if r.abs().max() == 0.0 {
            break;
        }
        let j = Matrix3::new(
            2.0 * l.x - 2.0 * c[0] * l.y,
            2.0 * l.y - 2.0 * c[0] * l.x,
            0.0,
            2.0 * l.x - 2.0 * c[1] * l.z,
            0.0,
            2.0 * l.z - 2.0 * c[1] * l.x,
            0.0,
            2.0 * l.y - 2.0 * c[2] * l.z,
            2.0 * l.z - 2.0 * c[2] * l.y,
        );
        let Some(inv) = j.try_inverse() else { break };
        let next = l - inv * r;
        if !next.iter().all(|x| x.is_finite()) || depth_residuals(&next, c, a).norm() >= r.norm() {
            break;
        }
        l = next;
    }
    l
}

/// The rigid transform taking three model points onto three camera-frame points (exact when the
/// two triangles are congruent): R from the two triangles' orthonormal frames, then t.
pub(crate) fn pose_from_three(world: &[Point3; 3], cam: &[Point3; 3]) -> Option<ModelToCamera> {
    let frame = |p: &[Point3; 3]| -> Option<Matrix3> {
        let e1 = (p[1] - p[0]).try_normalize(1e-300)?;
        let e3 = e1.cross(&(p[2] - p[0])).try_normalize(1e-300)?;
        let e2 = e3.cross(&e1);
        Some(Matrix3::from_columns(&[e1, e2, e3]))
    };
    let (fw, fc) = (frame(world)?, frame(cam)?);
    let rotation = fc * fw.transpose();
    let centroid_w = (world[0].coords + world[1].coords + world[2].coords) / 3.0;
    let centroid_c = (cam[0].coords + cam[1].coords + cam[2].coords) / 3.0;
    let translation = centroid_c - rotation * centroid_w;
    if !rotation
        .iter()
        .chain(translation.iter())
        .all(|x| x.is_finite())
    {
        return None;
    }
    Some(ModelToCamera {
        rotation,
        translation,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{exp_so3, rotation_angle_between};
    use crate::rng::Pcg32;

    #[test]
    fn cubic_roots_match_a_factored_cubic() {
        // (x − 1)(x + 2)(x − 3) = x³ − 2x² − 5x + 6.
        let mut r = real_cubic_roots(1.0, -2.0, -5.0, 6.0);
        r.sort_by(|a, b| a.total_cmp(b));
        assert_eq!(r.len(), 3);
        for (x, want) in r.iter().zip([-2.0, 1.0, 3.0]) {
            assert!((x - want).abs() < 1e-12, "{r:?}");
        }
        // x³ + x + 1: one real root near −0.6823.
        let r = real_cubic_roots(1.0, 0.0, 1.0, 1.0);
        assert_eq!(r.len(), 1);
        assert!((r[0] + 0.682_327_803_828_019_3).abs() < 1e-12);
    }

    #[test]
    fn recovers_random_poses_exactly() {
        let mut rng = Pcg32::new(7, 1);
        let mut found = 0;
        for _ in 0..500 {
            let w = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 1.5;
            let pose = ModelToCamera {
                rotation: exp_so3(&w),
                translation: Vector3::new(
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(3.0, 8.0),
                ),
            };
            let world = [0, 1, 2].map(|_| {
                Point3::new(
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                )
            });
            let bearings = world.map(|x| pose.apply(&x).coords);
            let sols = p3p(&world, &bearings);
            assert!(sols.len() <= 4);
            let best = sols
                .iter()
                .map(|s| {
                    rotation_angle_between(&s.rotation, &pose.rotation)
                        + (s.translation - pose.translation).norm()
                })
                .fold(f64::INFINITY, f64::min);
            if best < 1e-6 {
                found += 1;
            }
            // Every returned pose must satisfy the constraints: each point on its ray, in front.
            for s in &sols {
                for i in 0..3 {
                    let p = s.apply(&world[i]).coords;
                    assert!(p.z > 0.0);
                    assert!(p.normalize().dot(&bearings[i].normalize()) > 1.0 - 1e-9);
                }
            }
        }
        assert!(
            found >= 495,
            "true pose among the solutions in only {found} of 500"
        );
    }

    #[test]
    fn collinear_points_give_no_solution() {
        let world = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(2.0, 0.0, 0.0),
        ];
        let b = [
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.1, 0.0, 1.0),
            Vector3::new(0.2, 0.0, 1.0),
        ];
        assert!(p3p(&world, &b).is_empty());
    }
}
