//! The camera and pose contract, stated once for the whole project.
//!
//! - **Model frame**: the mesh as the glTF file gives it after node transforms, metres, +Y up,
//!   resting on y = 0.
//! - **Pose**: `X_cam = R · X_model + t` ([`ModelToCamera`]; R a rotation, t in metres), camera axes
//!   as OpenCV: x right, y down, z forward.
//! - **Intrinsics**: pinhole, square pixels, principal point exactly at the image centre
//!   ([`Intrinsics`]): `u = f·Xc/Zc + W/2`, `v = f·Yc/Zc + H/2`. The image spans [0, W] × [0, H]; the
//!   centre of pixel (i, j) is (i + 0.5, j + 0.5).
//! - **Degrees of freedom**: rotation (3), translation (3) and the focal length f (1).
//! - JSON carries R row-major as `[[r00, r01, r02], [r10, ...], ...]`.

use super::{
    Matrix3, Point2, Point3, Real, Vector3, axis_angle, det, is_rotation, nearest_rotation,
};

/// Errors in building a camera or a pose from user-supplied numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// The focal length is zero, negative or not finite.
    #[error("the focal length must be a positive finite number of pixels (got {0})")]
    BadFocal(Real),
    /// The image has a zero side.
    #[error("the image must be at least 1 × 1 pixel (got {0} × {1})")]
    EmptyImage(u32, u32),
    /// R is not a rotation.
    #[error("R is not a rotation matrix (orthonormal with determinant +1)")]
    NotARotation,
    /// A number is NaN or infinite.
    #[error("the pose holds a NaN or infinite number")]
    NotFinite,
}

/// A rigid model-to-camera transform: `X_cam = R · X_model + t` (the module's contract).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelToCamera {
    /// R: its rows are the camera's x, y, z axes expressed in the model frame.
    pub rotation: Matrix3,
    /// t in metres: the model origin in camera coordinates.
    pub translation: Vector3,
}

impl ModelToCamera {
    /// The identity pose (model frame = camera frame).
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A pose from R and t, checked: R must be a rotation within 1e-6, everything finite.
    pub fn new(rotation: Matrix3, translation: Vector3) -> Result<Self, CameraError> {
        if !translation.iter().all(|x| x.is_finite()) || !rotation.iter().all(|x| x.is_finite()) {
            return Err(CameraError::NotFinite);
        }
        if !is_rotation(&rotation, 1e-6) {
            return Err(CameraError::NotARotation);
        }
        // Re-orthonormalise so that downstream maths sees an exact rotation.
        Ok(Self {
            rotation: nearest_rotation(&rotation),
            translation,
        })
    }

    /// A pose from the JSON form: R row-major and t.
    pub fn from_rows(r: [[Real; 3]; 3], t: [Real; 3]) -> Result<Self, CameraError> {
        let m = Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        );
        Self::new(m, Vector3::new(t[0], t[1], t[2]))
    }

    /// R row-major, as the JSON contract carries it.
    pub fn rows(&self) -> [[Real; 3]; 3] {
        let r = &self.rotation;
        [
            [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
            [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
            [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
        ]
    }

    /// t as an array, as the JSON contract carries it.
    pub fn t_array(&self) -> [Real; 3] {
        [self.translation.x, self.translation.y, self.translation.z]
    }

    /// A model point in camera coordinates.
    #[inline]
    pub fn apply(&self, x_model: &Point3) -> Point3 {
        Point3::from(self.rotation * x_model.coords + self.translation)
    }

    /// A model-frame direction in camera coordinates.
    #[inline]
    pub fn apply_vector(&self, v_model: &Vector3) -> Vector3 {
        self.rotation * v_model
    }

    /// The inverse transform: a camera point in model coordinates.
    #[inline]
    pub fn unapply(&self, x_cam: &Point3) -> Point3 {
        Point3::from(self.rotation.transpose() * (x_cam.coords - self.translation))
    }

    /// The model turned by `angle` radians about its vertical axis (+Y, glTF's up) through the
    /// model point `pivot`: R' = R·D, t' = t + R(pivot − D·pivot), D the turn. The model stays
    /// upright and the pivot stays where it was in front of the camera.
    pub fn turned_about_vertical(&self, pivot: &Point3, angle: Real) -> Self {
        let (s, c) = (det::sin(angle), det::cos(angle));
        let d = Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c);
        Self {
            rotation: self.rotation * d,
            translation: self.translation + self.rotation * (pivot.coords - d * pivot.coords),
        }
    }

    /// The camera centre in model coordinates: `-Rᵀ t`.
    pub fn camera_centre(&self) -> Point3 {
        Point3::from(-(self.rotation.transpose() * self.translation))
    }

    /// The pose looking at `target` (model frame) from a point on a sphere around it.
    ///
    /// The camera sits at `target + d · (cos e · sin a, sin e, cos e · cos a)` (e = elevation above the
    /// floor, a = azimuth about +Y, d = distance in metres), looks at the target with image "up" along
    /// +Y, then turns by `roll` about its optical axis (positive roll turns the image content
    /// clockwise on screen). Angles in degrees. Azimuth 0 looks along −Z at the model's +Z face.
    pub fn look_at(view: &Orbit) -> Self {
        let (e, a) = (
            view.elevation_deg.to_radians(),
            view.azimuth_deg.to_radians(),
        );
        let dir = Vector3::new(
            det::cos(e) * det::sin(a),
            det::sin(e),
            det::cos(e) * det::cos(a),
        );
        let centre = view.target.coords + dir * view.distance_m;
        let z = -dir; // forward
        let down = Vector3::new(0.0, -1.0, 0.0);
        let mut x = down.cross(&z);
        if x.norm() < 1e-12 {
            // Looking straight down or up: pick +X as "right".
            x = Vector3::new(1.0, 0.0, 0.0);
        }
        let x = x.normalize();
        let y = z.cross(&x);
        let r0 = Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
        let roll = axis_angle(&Vector3::z(), view.roll_deg.to_radians());
        let rotation = roll * r0;
        let translation = -(rotation * centre);
        Self {
            rotation,
            translation,
        }
    }

    /// The orbit that gives this pose's rotation: the inverse of [`look_at`](Self::look_at) followed
    /// by [`shifted_to_pixel`](Self::shifted_to_pixel). Elevation and azimuth come from the optical
    /// axis, roll from the rotation about it, and the distance is the depth of `target`; so
    /// `look_at(orbit_about(p, target)).shifted_to_pixel(k, target, k.project(p·target))` is `p` again.
    pub fn orbit_about(&self, target: &Point3) -> Orbit {
        let forward = self.rotation.row(2).transpose();
        let dir = -forward;
        let elevation = det::atan2(dir.y, (dir.x * dir.x + dir.z * dir.z).sqrt()).to_degrees();
        let azimuth = det::atan2(dir.x, dir.z).to_degrees();
        let distance_m = self.apply(target).z;
        let no_roll = Self::look_at(&Orbit {
            elevation_deg: elevation,
            azimuth_deg: azimuth,
            roll_deg: 0.0,
            distance_m,
            target: *target,
        });
        // R = Rz(roll) · R0, so Rz(roll) = R · R0ᵀ, whose first column gives the angle.
        let rz = self.rotation * no_roll.rotation.transpose();
        let roll_deg = det::atan2(rz[(1, 0)], rz[(0, 0)]).to_degrees();
        Orbit {
            elevation_deg: elevation,
            azimuth_deg: azimuth,
            roll_deg,
            distance_m,
            target: *target,
        }
    }

    /// The same rotation, translated so that `anchor` (model frame) projects to `pixel` at the same
    /// depth. This is how the page's "image position" sliders move an outline across the photo.
    pub fn shifted_to_pixel(&self, k: &Intrinsics, anchor: &Point3, pixel: &Point2) -> Self {
        let p = self.apply(anchor);
        let wanted = k.back_project(pixel, p.z);
        Self {
            rotation: self.rotation,
            translation: self.translation + (wanted - p),
        }
    }
}

/// Parameters of [`ModelToCamera::look_at`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// Degrees above the floor plane (y = 0 of the model). Default: 20.
    pub elevation_deg: Real,
    /// Degrees about +Y; 0 sees the model's +Z face. Default: 30.
    pub azimuth_deg: Real,
    /// Degrees about the optical axis. Default: 0.
    pub roll_deg: Real,
    /// Camera-to-target distance in metres. Default: 3.
    pub distance_m: Real,
    /// The point looked at, model frame. Default: the origin.
    pub target: Point3,
}

impl Default for Orbit {
    fn default() -> Self {
        Self {
            elevation_deg: 20.0,
            azimuth_deg: 30.0,
            roll_deg: 0.0,
            distance_m: 3.0,
            target: Point3::origin(),
        }
    }
}

/// Pinhole intrinsics with square pixels and the principal point at the image centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length in pixels.
    pub focal_px: Real,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Intrinsics {
    /// Checked intrinsics: `focal_px` positive and finite, both sides at least 1.
    pub fn new(focal_px: Real, width: u32, height: u32) -> Result<Self, CameraError> {
        if !(focal_px.is_finite() && focal_px > 0.0) {
            return Err(CameraError::BadFocal(focal_px));
        }
        if width == 0 || height == 0 {
            return Err(CameraError::EmptyImage(width, height));
        }
        Ok(Self {
            focal_px,
            width,
            height,
        })
    }

    /// The principal point (W/2, H/2).
    #[inline]
    pub fn principal(&self) -> Point2 {
        Point2::new(self.width as Real * 0.5, self.height as Real * 0.5)
    }

    /// The projection of a camera-frame point, or `None` when it is not in front of the camera.
    #[inline]
    pub fn project(&self, x_cam: &Point3) -> Option<Point2> {
        if !(x_cam.z > 0.0) {
            return None;
        }
        Some(self.project_unchecked(x_cam))
    }

    /// `u = f·X/Z + W/2, v = f·Y/Z + H/2`, without checking that Z > 0.
    #[inline]
    pub fn project_unchecked(&self, x_cam: &Point3) -> Point2 {
        let c = self.principal();
        Point2::new(
            self.focal_px * x_cam.x / x_cam.z + c.x,
            self.focal_px * x_cam.y / x_cam.z + c.y,
        )
    }

    /// The camera-frame point at depth `z` (along the optical axis) that projects to `pixel`.
    #[inline]
    pub fn back_project(&self, pixel: &Point2, z: Real) -> Point3 {
        let c = self.principal();
        Point3::new(
            (pixel.x - c.x) * z / self.focal_px,
            (pixel.y - c.y) * z / self.focal_px,
            z,
        )
    }

    /// The camera-frame ray direction (z = 1) through `pixel`.
    #[inline]
    pub fn ray(&self, pixel: &Point2) -> Vector3 {
        self.back_project(pixel, 1.0).coords
    }

    /// The centre of pixel (i, j): (i + 0.5, j + 0.5).
    #[inline]
    pub fn pixel_centre(i: u32, j: u32) -> Point2 {
        Point2::new(i as Real + 0.5, j as Real + 0.5)
    }

    /// The same camera for an image scaled by `s` (focal length and sides scale together).
    pub fn scaled(&self, s: Real, width: u32, height: u32) -> Result<Self, CameraError> {
        Self::new(self.focal_px * s, width, height)
    }
}

/// A camera: intrinsics and the model-to-camera pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Intrinsics (focal length and image size).
    pub intrinsics: Intrinsics,
    /// The pose of the model in the camera frame.
    pub pose: ModelToCamera,
}

impl Camera {
    /// The projection of a model point, or `None` when it is behind the camera.
    #[inline]
    pub fn project(&self, x_model: &Point3) -> Option<Point2> {
        self.intrinsics.project(&self.pose.apply(x_model))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::exp_so3;

    fn k() -> Intrinsics {
        Intrinsics::new(700.0, 640, 480).expect("valid intrinsics")
    }

    #[test]
    fn project_back_project_round_trip() {
        let k = k();
        for (x, y, z) in [
            (0.3, -0.2, 2.5),
            (-1.0, 0.7, 10.0),
            (0.0, 0.0, 0.1),
            (5.0, 3.0, 4.0),
        ] {
            let p = Point3::new(x, y, z);
            let uv = k.project(&p).expect("in front");
            let back = k.back_project(&uv, z);
            assert!((back - p).norm() < 1e-9, "{p:?} -> {uv:?} -> {back:?}");
        }
    }

    #[test]
    fn principal_point_is_the_image_centre_not_a_pixel_centre() {
        let k = k();
        let uv = k.project(&Point3::new(0.0, 0.0, 3.0)).expect("in front");
        assert_eq!(uv, Point2::new(320.0, 240.0));
        // Pixel (0, 0) covers [0, 1]²; its centre is (0.5, 0.5).
        assert_eq!(Intrinsics::pixel_centre(0, 0), Point2::new(0.5, 0.5));
        // The ray through the centre of pixel (319, 239) points slightly up-left of the axis.
        let r = k.ray(&Intrinsics::pixel_centre(319, 239));
        assert!((r.x - (-0.5 / 700.0)).abs() < 1e-15 && (r.y - (-0.5 / 700.0)).abs() < 1e-15);
    }

    #[test]
    fn points_behind_the_camera_do_not_project() {
        assert!(k().project(&Point3::new(0.0, 0.0, -1.0)).is_none());
        assert!(k().project(&Point3::new(0.0, 0.0, 0.0)).is_none());
    }

    #[test]
    fn look_at_target_lands_on_the_image_centre() {
        let k = k();
        for (e, a, r, d) in [
            (20.0, 30.0, 0.0, 3.0),
            (45.0, -170.0, 4.0, 1.5),
            (5.0, 91.0, -3.0, 8.0),
            (89.0, 0.0, 0.0, 2.0),
        ] {
            let target = Point3::new(0.1, 0.4, -0.2);
            let pose = ModelToCamera::look_at(&Orbit {
                elevation_deg: e,
                azimuth_deg: a,
                roll_deg: r,
                distance_m: d,
                target,
            });
            assert!(is_rotation(&pose.rotation, 1e-12));
            let uv = Camera {
                intrinsics: k,
                pose,
            }
            .project(&target)
            .expect("in front");
            assert!((uv - k.principal()).norm() < 1e-9, "{uv:?}");
            assert!((pose.apply(&target).z - d).abs() < 1e-12);
            assert!((pose.camera_centre() - target).norm() - d < 1e-12);
        }
    }

    #[test]
    fn look_at_keeps_up_up_and_right_right() {
        let k = k();
        let pose = ModelToCamera::look_at(&Orbit {
            elevation_deg: 10.0,
            azimuth_deg: 0.0,
            roll_deg: 0.0,
            distance_m: 3.0,
            target: Point3::origin(),
        });
        let cam = Camera {
            intrinsics: k,
            pose,
        };
        let up = cam.project(&Point3::new(0.0, 0.5, 0.0)).expect("in front");
        let right = cam.project(&Point3::new(0.5, 0.0, 0.0)).expect("in front");
        assert!(up.y < 240.0, "model +Y must be up in the image (smaller v)");
        assert!(
            right.x > 320.0,
            "model +X must be on the right at azimuth 0"
        );
    }

    #[test]
    fn pose_json_round_trip_and_validation() {
        let pose = ModelToCamera::new(
            exp_so3(&Vector3::new(0.1, 0.2, 0.3)),
            Vector3::new(0.1, 0.2, 3.0),
        )
        .expect("valid");
        let back = ModelToCamera::from_rows(pose.rows(), pose.t_array()).expect("valid");
        assert!((back.rotation - pose.rotation).abs().max() < 1e-12);
        assert_eq!(
            ModelToCamera::from_rows(
                [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                [0.0; 3]
            ),
            Err(CameraError::NotARotation)
        );
        assert_eq!(
            ModelToCamera::from_rows(
                [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                [f64::NAN, 0.0, 0.0]
            ),
            Err(CameraError::NotFinite)
        );
        assert!(
            Intrinsics::new(0.0, 10, 10).is_err()
                && Intrinsics::new(f64::INFINITY, 10, 10).is_err()
        );
        assert!(Intrinsics::new(10.0, 0, 10).is_err());
    }

    #[test]
    fn orbit_about_inverts_look_at() {
        for (e, a, r, d) in [
            (20.0, 30.0, 0.0, 3.0),
            (45.0, -170.0, 4.0, 1.5),
            (5.0, 91.0, -3.0, 8.0),
        ] {
            let target = Point3::new(0.1, 0.4, -0.2);
            let pose = ModelToCamera::look_at(&Orbit {
                elevation_deg: e,
                azimuth_deg: a,
                roll_deg: r,
                distance_m: d,
                target,
            });
            let o = pose.orbit_about(&target);
            assert!(
                (o.elevation_deg - e).abs() < 1e-9 && (o.azimuth_deg - a).abs() < 1e-9,
                "{o:?}"
            );
            assert!(
                (o.roll_deg - r).abs() < 1e-9 && (o.distance_m - d).abs() < 1e-12,
                "{o:?}"
            );
            // A shifted pose comes back exactly after look_at + shift.
            let k = k();
            let shifted = pose.shifted_to_pixel(&k, &target, &Point2::new(100.0, 300.0));
            let o = shifted.orbit_about(&target);
            let px = k.project(&shifted.apply(&target)).expect("in front");
            let again = ModelToCamera::look_at(&o).shifted_to_pixel(&k, &target, &px);
            assert!((again.rotation - shifted.rotation).abs().max() < 1e-12);
            assert!((again.translation - shifted.translation).norm() < 1e-9);
        }
    }

    #[test]
    fn shifted_to_pixel_moves_the_anchor_and_keeps_depth() {
        let k = k();
        let pose = ModelToCamera::look_at(&Orbit::default());
        let anchor = Point3::new(0.0, 0.2, 0.0);
        let moved = pose.shifted_to_pixel(&k, &anchor, &Point2::new(100.0, 400.0));
        let uv = Camera {
            intrinsics: k,
            pose: moved,
        }
        .project(&anchor)
        .expect("in front");
        assert!((uv - Point2::new(100.0, 400.0)).norm() < 1e-9);
        assert!((moved.apply(&anchor).z - pose.apply(&anchor).z).abs() < 1e-12);
    }

    #[test]
    fn a_turn_about_the_vertical_keeps_the_pivot_and_the_up_axis_and_twelve_make_a_circle() {
        let pose = ModelToCamera::look_at(&Orbit {
            target: Point3::new(0.1, 0.4, -0.2),
            distance_m: 3.0,
            elevation_deg: 25.0,
            azimuth_deg: 40.0,
            roll_deg: 5.0,
        });
        let pivot = Point3::new(0.3, 0.5, -0.1);
        let turned = pose.turned_about_vertical(&pivot, std::f64::consts::FRAC_PI_2);
        assert!(
            (turned.apply(&pivot) - pose.apply(&pivot)).norm() < 1e-12,
            "the pivot moved"
        );
        let up = Vector3::y();
        assert!(
            (turned.apply_vector(&up) - pose.apply_vector(&up)).norm() < 1e-12,
            "the up axis moved"
        );
        assert!(is_rotation(&turned.rotation, 1e-12));
        // A quarter turn moves a point off the axis: +X of the model goes where −Z was (D·x = −z).
        let x = Point3::new(pivot.x + 1.0, pivot.y, pivot.z);
        let minus_z = Point3::new(pivot.x, pivot.y, pivot.z - 1.0);
        assert!(
            (turned.apply(&x) - pose.apply(&minus_z)).norm() < 1e-12,
            "{:?}",
            turned.apply(&x)
        );
        let mut p = pose;
        for _ in 0..12 {
            p = p.turned_about_vertical(&pivot, std::f64::consts::TAU / 12.0);
        }
        assert!(
            (p.rotation - pose.rotation).norm() < 1e-12
                && (p.translation - pose.translation).norm() < 1e-12
        );
    }
}
