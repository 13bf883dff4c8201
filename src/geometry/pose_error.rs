//! The pose error of Eq. 9 (Lim, Pirsiavash, Torralba, ICCV 2013, §5):
//! `err(E_e, E_gt) = Σ_i ‖E_e X_i − E_gt X_i‖₂ / Σ_i ‖E_gt X_i‖₂` over the model's vertices X_i,
//! with `E X = R·X + t` (the pose contract of [`crate::geometry::camera`]). It is the mean
//! displacement of the vertices relative to their mean distance from the camera: a unitless number,
//! close to an average viewing-angle error (radians) when small. The focal length plays no part.

use crate::geometry::camera::ModelToCamera;
use crate::geometry::{Point3, Real};

/// Eq. 9 over `vertices` (model frame, after node transforms).
///
/// When the denominator is zero (no vertices, or all of them at the camera centre) the error is
/// undefined; it is returned as `+∞` so that such a pose never counts as correct.
pub fn pose_error(vertices: &[Point3], estimate: &ModelToCamera, truth: &ModelToCamera) -> Real {
    let mut displacement = 0.0;
    let mut distance = 0.0;
    for x in vertices {
        let gt = truth.apply(x);
        displacement += (estimate.apply(x) - gt).norm();
        distance += gt.coords.norm();
    }
    if distance > 0.0 {
        displacement / distance
    } else {
        Real::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Matrix3, Vector3, axis_angle};

    fn two_points() -> Vec<Point3> {
        vec![Point3::new(1.0, 0.0, 0.0), Point3::new(-1.0, 0.0, 0.0)]
    }

    fn truth() -> ModelToCamera {
        ModelToCamera::new(Matrix3::identity(), Vector3::new(0.0, 0.0, 5.0)).unwrap()
    }

    #[test]
    fn a_translation_offset_by_hand() {
        // Both points move by 0.1; each lies √26 from the camera: err = 0.2 / (2√26).
        let est = ModelToCamera::new(Matrix3::identity(), Vector3::new(0.1, 0.0, 5.0)).unwrap();
        let e = pose_error(&two_points(), &est, &truth());
        assert!((e - 0.1 / 26f64.sqrt()).abs() < 1e-15, "{e}");
        assert_eq!(pose_error(&two_points(), &truth(), &truth()), 0.0);
    }

    #[test]
    fn a_rotation_by_hand() {
        // 90° about the camera z axis: (±1, 0, 0) → (0, ±1, 0), each displaced by √2; err = √2/√26.
        let est = ModelToCamera::new(
            axis_angle(&Vector3::z(), std::f64::consts::FRAC_PI_2),
            Vector3::new(0.0, 0.0, 5.0),
        )
        .unwrap();
        let e = pose_error(&two_points(), &est, &truth());
        assert!((e - (2.0f64 / 26.0).sqrt()).abs() < 1e-12, "{e}");
        // 180° about y swaps the two points: displacement 2 each, err = 2/√26.
        let flip = ModelToCamera::new(
            axis_angle(&Vector3::y(), std::f64::consts::PI),
            Vector3::new(0.0, 0.0, 5.0),
        )
        .unwrap();
        let e = pose_error(&two_points(), &flip, &truth());
        assert!((e - 2.0 / 26f64.sqrt()).abs() < 1e-12, "{e}");
    }

    #[test]
    fn no_vertices_is_never_correct() {
        assert_eq!(pose_error(&[], &truth(), &truth()), Real::INFINITY);
    }
}
