//! Geometry: the camera and pose contract, rotations, and deterministic scalar maths.
//!
//! Every frame, unit and convention of the project is stated once, in [`camera`]; other modules
//! refer to it rather than restating it.

pub mod camera;
pub mod lm;
pub mod p3p;
pub mod pnp;
pub mod pose_error;

/// The project's scalar type for geometry.
pub type Real = f64;
/// A point in 3D (model or camera frame, as the name of the holder says).
pub type Point3 = nalgebra::Point3<Real>;
/// A vector in 3D.
pub type Vector3 = nalgebra::Vector3<Real>;
/// A point in the image plane, in pixels (see [`camera`] for the pixel-centre convention).
pub type Point2 = nalgebra::Point2<Real>;
/// A vector in the image plane, in pixels.
pub type Vector2 = nalgebra::Vector2<Real>;
/// A 3×3 matrix.
pub type Matrix3 = nalgebra::Matrix3<Real>;

/// Deterministic transcendental functions.
///
/// `f64::sin` and friends call the platform's libm natively (glibc) but a Rust port in wasm32, and
/// the two may differ in the last bit. Poses built from angles must be bit-identical natively and in
/// wasm (the same seed gives the same detections everywhere), so the core calls the pure-Rust `libm`
/// crate everywhere. `sqrt` is exactly rounded by IEEE 754 on every target and needs no wrapper.
pub mod det {
    use super::Real;

    /// sin(x), bit-identical on every target.
    #[inline]
    pub fn sin(x: Real) -> Real {
        libm::sin(x)
    }
    /// cos(x), bit-identical on every target.
    #[inline]
    pub fn cos(x: Real) -> Real {
        libm::cos(x)
    }
    /// atan2(y, x), bit-identical on every target.
    #[inline]
    pub fn atan2(y: Real, x: Real) -> Real {
        libm::atan2(y, x)
    }
    /// acos(x) with x clamped to [-1, 1], bit-identical on every target.
    #[inline]
    pub fn acos(x: Real) -> Real {
        libm::acos(x.clamp(-1.0, 1.0))
    }
    /// tan(x), bit-identical on every target.
    #[inline]
    pub fn tan(x: Real) -> Real {
        libm::tan(x)
    }
    /// exp(x), bit-identical on every target.
    #[inline]
    pub fn exp(x: Real) -> Real {
        libm::exp(x)
    }
    /// ln(x), bit-identical on every target.
    #[inline]
    pub fn ln(x: Real) -> Real {
        libm::log(x)
    }
    /// x^y, bit-identical on every target.
    #[inline]
    pub fn pow(x: Real, y: Real) -> Real {
        libm::pow(x, y)
    }
}

/// The rotation by `angle` radians about the unit `axis` (Rodrigues), with deterministic trig.
pub fn axis_angle(axis: &Vector3, angle: Real) -> Matrix3 {
    let n = axis.norm();
    if n == 0.0 || !n.is_finite() {
        return Matrix3::identity();
    }
    let k = axis / n;
    let (s, c) = (det::sin(angle), det::cos(angle));
    let kx = Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    Matrix3::identity() + kx * s + kx * kx * (1.0 - c)
}

/// The rotation `exp([w]×)` for a rotation vector `w` (axis × angle in radians).
pub fn exp_so3(w: &Vector3) -> Matrix3 {
    axis_angle(w, w.norm())
}

/// The rotation vector (axis × angle, angle in [0, π]) of a rotation matrix.
pub fn log_so3(r: &Matrix3) -> Vector3 {
    let cos_angle = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let angle = det::acos(cos_angle);
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    if angle < 1e-7 {
        return v * 0.5;
    }
    if std::f64::consts::PI - angle < 1e-6 {
        // Near π the antisymmetric part vanishes: read the axis off the symmetric part.
        let b = (r + Matrix3::identity()) * 0.5;
        let (i, _) = (0..3)
            .map(|i| (i, b[(i, i)]))
            .fold((0, f64::MIN), |a, x| if x.1 > a.1 { x } else { a });
        let mut axis = b.column(i).into_owned();
        axis /= axis.norm();
        return axis * angle;
    }
    v * (angle / (2.0 * det::sin(angle)))
}

/// The geodesic angle in radians between two rotations.
pub fn rotation_angle_between(a: &Matrix3, b: &Matrix3) -> Real {
    let d = a.transpose() * b;
    det::acos((d.trace() - 1.0) * 0.5)
}

/// Whether a matrix is a rotation (orthonormal, determinant +1) within `tol`.
pub fn is_rotation(r: &Matrix3, tol: Real) -> bool {
    r.iter().all(|x| x.is_finite())
        && (r.transpose() * r - Matrix3::identity()).abs().max() <= tol
        && (r.determinant() - 1.0).abs() <= tol
}

/// The nearest rotation to `m` in the Frobenius norm, by Newton's iteration for the polar factor
/// (`X ← (X + X⁻ᵀ)/2`, Higham 1986). Written without SVD on purpose: nalgebra's SVD calls the
/// platform's `hypot`, which may differ between native and wasm in the last bit; this uses only
/// arithmetic and is bit-identical everywhere. A singular or non-finite `m` gives the identity.
pub fn nearest_rotation(m: &Matrix3) -> Matrix3 {
    let mut x = *m;
    if x.determinant() < 0.0 {
        // The nearest proper rotation of a reflection: flip the axis of least stretch afterwards is
        // what SVD would do; here flip the whole matrix, which is right for the near-rotations we see.
        x = -x;
    }
    for _ in 0..30 {
        let Some(inv) = x.try_inverse() else {
            return Matrix3::identity();
        };
        let next = (x + inv.transpose()) * 0.5;
        let change = (next - x).abs().max();
        x = next;
        if !change.is_finite() {
            return Matrix3::identity();
        }
        if change < 1e-15 {
            break;
        }
    }
    if x.iter().all(|v| v.is_finite()) {
        x
    } else {
        Matrix3::identity()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_log_round_trip() {
        for w in [
            Vector3::new(0.1, -0.2, 0.3),
            Vector3::new(0.0, 0.0, 1e-9),
            Vector3::new(3.0, 0.5, -0.2).normalize() * 3.1,
            Vector3::new(0.0, 1.0, 0.0) * std::f64::consts::PI,
        ] {
            let r = exp_so3(&w);
            assert!(is_rotation(&r, 1e-12));
            let back = exp_so3(&log_so3(&r));
            assert!((back - r).abs().max() < 1e-9, "{w:?}");
        }
    }

    #[test]
    fn nearest_rotation_fixes_a_perturbed_rotation() {
        let r = exp_so3(&Vector3::new(0.3, 0.2, -0.4));
        let noisy = r + Matrix3::from_element(1e-4);
        let fixed = nearest_rotation(&noisy);
        assert!(is_rotation(&fixed, 1e-12));
        assert!(rotation_angle_between(&fixed, &r) < 1e-3);
    }
}
