//! The manual pose preview of the page's sliders and of `finepose outline`: a look-at camera around the
//! model's bounding-box centre, moved so that the centre lands on a chosen image position, and the
//! visible outline of the model at that camera as line segments.

use crate::geometry::Point2;
use crate::geometry::camera::{Camera, CameraError, Intrinsics, ModelToCamera, Orbit};
use crate::model::edges::MeshEdges;
use crate::model::mesh::Mesh;
use crate::render::{OUTLINE_CREASE_DEG, Renderer};

/// What the sliders say. Angles in degrees, distance in metres, focal length and position in pixels
/// of an image `width × height`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct PreviewView {
    /// Degrees about +Y; 0 sees the model's +Z face.
    pub azimuth: f64,
    /// Degrees above the floor.
    pub elevation: f64,
    /// Degrees about the optical axis.
    pub roll: f64,
    /// Camera to bounding-box centre, metres.
    pub distance: f64,
    /// Focal length in pixels.
    pub focal: f64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Where the bounding-box centre lands, pixels.
    pub x: f64,
    /// Where the bounding-box centre lands, pixels.
    pub y: f64,
}

/// The camera the sliders describe (checked: focal length positive, image non-empty, numbers finite).
pub fn preview_camera(mesh: &Mesh, v: &PreviewView) -> Result<Camera, CameraError> {
    let intrinsics = Intrinsics::new(v.focal, v.width, v.height)?;
    if ![v.azimuth, v.elevation, v.roll, v.distance, v.x, v.y]
        .iter()
        .all(|x| x.is_finite())
    {
        return Err(CameraError::NotFinite);
    }
    let target = mesh.bounds().centre();
    let orbit = Orbit {
        elevation_deg: v.elevation,
        azimuth_deg: v.azimuth,
        roll_deg: v.roll,
        distance_m: v.distance,
        target,
    };
    let pose = ModelToCamera::look_at(&orbit).shifted_to_pixel(
        &intrinsics,
        &target,
        &Point2::new(v.x, v.y),
    );
    // Finite sliders can still overflow (a distance of 1e300 at a focal of 1e-9 px moves the model
    // by more than f64 holds): such a pose would put NaN into every projection.
    if !pose
        .translation
        .iter()
        .chain(pose.rotation.iter())
        .all(|x| x.is_finite())
    {
        return Err(CameraError::NotFinite);
    }
    Ok(Camera { intrinsics, pose })
}

/// The visible outline (silhouette, creases, boundaries) as flat `[x0, y0, x1, y1, ...]` in pixels,
/// the form a canvas draws and a typed array carries.
pub fn outline_flat(
    mesh: &Mesh,
    edges: &MeshEdges,
    renderer: &mut Renderer,
    camera: &Camera,
) -> Vec<f32> {
    let render = renderer.render(mesh, camera);
    crate::render::outline_segments(mesh, edges, render, OUTLINE_CREASE_DEG)
        .iter()
        .flat_map(|s| [s.a[0] as f32, s.a[1] as f32, s.b[0] as f32, s.b[1] as f32])
        .collect()
}

/// The slider settings that reproduce `camera` exactly (the inverse of [`preview_camera`]).
pub fn preview_view_of(mesh: &Mesh, camera: &Camera) -> PreviewView {
    let target = mesh.bounds().centre();
    let o = camera.pose.orbit_about(&target);
    let c = camera.pose.apply(&target);
    // The centre on the camera plane (z = 0) has no projection: put it at the principal point rather
    // than return NaN (the distance slider then reads 0).
    let px = if c.z != 0.0 {
        camera.intrinsics.project_unchecked(&c)
    } else {
        camera.intrinsics.principal()
    };
    PreviewView {
        azimuth: o.azimuth_deg,
        elevation: o.elevation_deg,
        roll: o.roll_deg,
        distance: o.distance_m,
        focal: camera.intrinsics.focal_px,
        width: camera.intrinsics.width,
        height: camera.intrinsics.height,
        x: px.x,
        y: px.y,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::catalog::by_name;

    #[test]
    fn slider_settings_round_trip_through_the_camera() {
        let mesh = by_name("lack").expect("catalog").mesh;
        let v = PreviewView {
            azimuth: -40.0,
            elevation: 25.0,
            roll: 3.0,
            distance: 2.5,
            focal: 800.0,
            width: 640,
            height: 480,
            x: 200.0,
            y: 300.0,
        };
        let cam = preview_camera(&mesh, &v).expect("valid");
        let back = preview_view_of(&mesh, &cam);
        for (a, b) in [
            (v.azimuth, back.azimuth),
            (v.elevation, back.elevation),
            (v.roll, back.roll),
            (v.distance, back.distance),
            (v.x, back.x),
            (v.y, back.y),
        ] {
            assert!((a - b).abs() < 1e-9, "{v:?} vs {back:?}");
        }
    }

    #[test]
    fn bad_slider_values_are_errors() {
        let mesh = by_name("lack").expect("catalog").mesh;
        let v = PreviewView {
            azimuth: f64::NAN,
            elevation: 25.0,
            roll: 3.0,
            distance: 2.5,
            focal: 800.0,
            width: 640,
            height: 480,
            x: 200.0,
            y: 300.0,
        };
        assert!(preview_camera(&mesh, &v).is_err());
        assert!(
            preview_camera(
                &mesh,
                &PreviewView {
                    azimuth: 0.0,
                    focal: 0.0,
                    ..v
                }
            )
            .is_err()
        );
    }
}
