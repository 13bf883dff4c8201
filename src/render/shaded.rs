//! Pictures of a render for views a person looks at: a headlight Lambertian grey from the
//! camera-frame normals, so every face reads by its slant (the labelling tool's model view), and the
//! colour-coded normal map of the paper's Fig. 9 (middle).

use super::raster::{NO_FACE, Render};

/// The render as RGBA bytes (row-major, 4 per pixel): covered pixels grey with brightness
/// `0.25 + 0.7·|n_z|` (n the camera-frame unit normal, so faces turned to the camera are brightest),
/// tinted slightly blue; empty pixels `background`.
pub fn shaded_rgba(render: &Render, background: [u8; 4]) -> Vec<u8> {
    per_face_rgba(render, background, |n| {
        let l = 0.25 + 0.7 * n[2].abs();
        let g = |c: f64| (255.0 * (l * c).clamp(0.0, 1.0)) as u8;
        [g(0.93), g(0.96), g(1.0), 255]
    })
}

/// RGBA bytes of a render whose covered pixels take the colour `colour` gives their face's
/// camera-frame normal ([`Render::facing_normal`], computed once per run of a face); empty pixels
/// `background`.
fn per_face_rgba(
    render: &Render,
    background: [u8; 4],
    colour: impl Fn([f64; 3]) -> [u8; 4],
) -> Vec<u8> {
    let mut out = Vec::with_capacity(render.face.len() * 4);
    let mut last = (NO_FACE, [0u8; 4]);
    for &f in &render.face {
        if f == NO_FACE {
            out.extend_from_slice(&background);
            continue;
        }
        if f != last.0 {
            last = (f, colour(render.facing_normal(f)));
        }
        out.extend_from_slice(&last.1);
    }
    out
}

/// The normal map of a render as RGBA bytes (row-major, 4 per pixel), the paper's Fig. 9 (middle):
/// each covered pixel's camera-frame unit normal n ([`Render::normals`], OpenCV axes, turned to the
/// camera) in the usual normal-map colours, i.e. expressed in a viewer frame with x right, y up and z
/// towards the viewer, `(r, g, b) = (1 + n_x, 1 − n_y, 1 − n_z) / 2`: a face turned to the camera is
/// (128, 128, 255) blue-violet, one facing right is pink-red, one facing up is green. Covered pixels are
/// opaque, empty ones `background`.
pub fn normals_rgba(render: &Render, background: [u8; 4]) -> Vec<u8> {
    let byte = |c: f64| (255.0 * (0.5 * c).clamp(0.0, 1.0)).round() as u8;
    per_face_rgba(render, background, |n| {
        [byte(1.0 + n[0]), byte(1.0 - n[1]), byte(1.0 - n[2]), 255]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};

    #[test]
    fn faces_turned_to_the_camera_are_brighter_than_slanted_ones() {
        let mesh = crate::model::catalog::by_name("lack")
            .expect("catalog")
            .mesh;
        let target = mesh.bounds().centre();
        // Straight down onto the top: the top faces the camera, the legs' sides are edge-on.
        let pose = ModelToCamera::look_at(&Orbit {
            elevation_deg: 89.0,
            azimuth_deg: 0.0,
            roll_deg: 0.0,
            distance_m: 6.0,
            target,
        });
        let cam = Camera {
            intrinsics: Intrinsics::new(600.0, 160, 120).expect("valid"),
            pose,
        };
        let r = crate::render::render(&mesh, &cam);
        let px = shaded_rgba(&r, [1, 2, 3, 255]);
        assert_eq!(px.len(), 160 * 120 * 4);
        assert_eq!(&px[..4], &[1, 2, 3, 255], "the corner is background");
        let centre = (60 * 160 + 80) * 4;
        assert!(
            px[centre] > 220,
            "the top seen from above is bright: {}",
            px[centre]
        );
    }

    /// A unit cube seen along its body diagonal from the +x, +y (up), +z side: three faces visible.
    fn cube_camera(azimuth_deg: f64, elevation_deg: f64) -> (crate::Mesh, Camera) {
        use crate::geometry::Point3;
        let mut b = crate::model::shapes::PartsBuilder::new();
        b.part(
            "cube",
            [crate::model::shapes::cuboid(
                Point3::new(-0.5, 0.0, -0.5),
                Point3::new(0.5, 1.0, 0.5),
            )],
        );
        let mesh = b.build().expect("a valid cube");
        let target = Point3::new(0.0, 0.5, 0.0);
        let pose = ModelToCamera::look_at(&Orbit {
            elevation_deg,
            azimuth_deg,
            roll_deg: 0.0,
            distance_m: 4.0,
            target,
        });
        (
            mesh,
            Camera {
                intrinsics: Intrinsics::new(400.0, 200, 200).expect("valid"),
                pose,
            },
        )
    }

    #[test]
    fn a_face_turned_to_the_camera_is_blue_violet_in_the_normal_map() {
        // Head-on at the +Z face: every covered pixel has n = (0, 0, −1) → (128, 128, 255).
        let (mesh, cam) = cube_camera(0.0, 0.0);
        let r = crate::render::render(&mesh, &cam);
        let px = normals_rgba(&r, [0, 0, 0, 0]);
        assert_eq!(px.len(), 200 * 200 * 4);
        assert_eq!(&px[..4], &[0, 0, 0, 0], "the corner is background");
        let centre = (100 * 200 + 100) * 4;
        assert_eq!(&px[centre..centre + 4], &[128, 128, 255, 255]);
        let covered = px.chunks_exact(4).filter(|p| p[3] == 255).count();
        assert_eq!(covered, r.covered());
        assert!(
            px.chunks_exact(4)
                .filter(|p| p[3] == 255)
                .all(|p| p == [128, 128, 255, 255]),
            "only the front face is seen"
        );
    }

    #[test]
    fn the_top_is_green_and_the_right_side_red_from_above_right() {
        // From the front-right, above: the top (model +Y, camera up) is green, the +X side faces
        // the viewer's right and is red.
        let (mesh, cam) = cube_camera(40.0, 30.0);
        let r = crate::render::render(&mesh, &cam);
        let px = normals_rgba(&r, [0, 0, 0, 0]);
        let at = |u: f64, v: f64| -> [u8; 4] {
            let c = cam
                .project(&crate::geometry::Point3::new(u, 1.0, v))
                .expect("in front");
            let i = (c.y as usize * 200 + c.x as usize) * 4;
            [px[i], px[i + 1], px[i + 2], px[i + 3]]
        };
        // The middle of the top face.
        let top = at(0.0, 0.0);
        assert!(
            top[1] > 200 && top[1] > top[0] && top[1] > top[2] - 60,
            "top {top:?}"
        );
        // A point on the +X side, half-way down.
        let c = cam
            .project(&crate::geometry::Point3::new(0.5, 0.5, 0.0))
            .expect("in front");
        let i = (c.y as usize * 200 + c.x as usize) * 4;
        let side = [px[i], px[i + 1], px[i + 2]];
        assert!(side[0] > 180 && side[0] > side[1], "+X side {side:?}");
    }
}
