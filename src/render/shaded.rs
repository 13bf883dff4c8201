//! A shaded picture of a render, for views a person looks at (the labelling tool's model view): a
//! headlight Lambertian grey from the camera-frame normals, so every face reads by its slant.

use super::raster::{NO_FACE, Render};

/// The render as RGBA bytes (row-major, 4 per pixel): covered pixels grey with brightness
/// `0.25 + 0.7·|n_z|` (n the camera-frame unit normal, so faces turned to the camera are brightest),
/// tinted slightly blue; empty pixels `background`.
pub fn shaded_rgba(render: &Render, background: [u8; 4]) -> Vec<u8> {
    let mut out = Vec::with_capacity(render.face.len() * 4);
    let mut last = (NO_FACE, [0u8; 4]);
    for &f in &render.face {
        if f == NO_FACE {
            out.extend_from_slice(&background);
            continue;
        }
        if f != last.0 {
            let n = render.facing_normal(f);
            let l = 0.25 + 0.7 * n[2].abs();
            let g = |c: f64| (255.0 * (l * c).clamp(0.0, 1.0)) as u8;
            last = (f, [g(0.93), g(0.96), g(1.0), 255]);
        }
        out.extend_from_slice(&last.1);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera, Orbit};

    #[test]
    fn faces_turned_to_the_camera_are_brighter_than_slanted_ones() {
        let mesh = crate::model::catalog::by_name("lack").expect("catalog").mesh;
        let target = mesh.bounds().centre();
        // Straight down onto the top: the top faces the camera, the legs' sides are edge-on.
        let pose = ModelToCamera::look_at(&Orbit { elevation_deg: 89.0, azimuth_deg: 0.0, roll_deg: 0.0, distance_m: 6.0, target });
        let cam = Camera { intrinsics: Intrinsics::new(600.0, 160, 120).expect("valid"), pose };
        let r = crate::render::render(&mesh, &cam);
        let px = shaded_rgba(&r, [1, 2, 3, 255]);
        assert_eq!(px.len(), 160 * 120 * 4);
        assert_eq!(&px[..4], &[1, 2, 3, 255], "the corner is background");
        let centre = (60 * 160 + 80) * 4;
        assert!(px[centre] > 220, "the top seen from above is bright: {}", px[centre]);
    }
}
