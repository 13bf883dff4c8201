//! A novel view of a detection with the photo's pixels projected onto the model as texture, the
//! paper's Fig. 9 (right): the model turned about its vertical axis, textured from the photograph.
//!
//! For each pixel of the novel view (the model turned by θ about the model +Y axis through the centre
//! of its bounding box, seen by the detection's camera): the surface point under the pixel centre
//! (from the triangle's inverse-depth plane, [`super::raster`] step 5), back to the model frame, to the
//! camera frame of the detected pose, projected into the photo ([`crate::geometry::camera`]). The
//! point takes the photo's colour there (bilinear) when it is what the photo shows, i.e. when the
//! render at the detected pose has the same triangle there, or a surface at the same depth (relative
//! difference ≤ [`SAME_SURFACE`]); points the photo does not show are shaded grey.

use super::raster::{NO_FACE, Render, Renderer};
use crate::geometry::camera::{Camera, Intrinsics, ModelToCamera};
use crate::geometry::{Matrix3, Point2, Point3, Vector3, axis_angle};
use crate::model::mesh::Mesh;
use image::RgbImage;

/// Relative inverse-depth difference under which a surface point counts as the one the photo shows
/// at the detected pose (a different triangle at the same depth: the other half of a quad). Default: 0.005.
pub const SAME_SURFACE: f64 = 0.005;

/// `pose` with the model first turned by `angle_deg` about the vertical (model +Y) axis through
/// `centre` (right-handed: positive turns +Z towards +X): `X ↦ centre + R_y(θ)(X − centre)`, then `pose`.
pub fn turned_about_vertical(
    pose: &ModelToCamera,
    centre: &Point3,
    angle_deg: f64,
) -> ModelToCamera {
    let turn: Matrix3 = axis_angle(&Vector3::y(), angle_deg.to_radians());
    let rotation = pose.rotation * turn;
    // R·(c + T(X − c)) + t = (R·T)·X + (t + R·c − R·T·c)
    let translation = pose.translation + pose.rotation * centre.coords - rotation * centre.coords;
    ModelToCamera {
        rotation,
        translation,
    }
}

/// A novel view, with what it shows counted.
#[derive(Debug, Clone, PartialEq)]
pub struct NovelPicture {
    /// RGBA bytes of the camera's image size, row-major, 4 per pixel.
    pub rgba: Vec<u8>,
    /// Pixels coloured from the photo.
    pub textured: usize,
    /// Model pixels the photo does not show (shaded grey).
    pub hidden: usize,
}

/// The render of a detection at its pose (kept: every turn of the novel view reads it) and the
/// rasterizer for the turned views.
#[derive(Debug, Clone)]
pub struct NovelView {
    at_pose: Render,
    centre: Point3,
    renderer: Renderer,
}

impl NovelView {
    /// Renders `mesh` at the detection's `camera` (pose and intrinsics of the photo's working size).
    pub fn new(mesh: &Mesh, camera: &Camera) -> Self {
        let at_pose = super::render(mesh, camera);
        Self {
            at_pose,
            centre: mesh.bounds().centre(),
            renderer: Renderer::new(),
        }
    }

    /// The render at the detected pose.
    pub fn at_pose(&self) -> &Render {
        &self.at_pose
    }

    /// The pose of the view turned by `angle_deg` (see [`turned_about_vertical`]).
    pub fn turned_pose(&self, angle_deg: f64) -> ModelToCamera {
        turned_about_vertical(&self.at_pose.camera.pose, &self.centre, angle_deg)
    }

    /// The model turned by `angle_deg` about its vertical axis, textured from `photo` (the image the
    /// detection was made in, at the camera's size); empty pixels `background` (module docs).
    pub fn picture(
        &mut self,
        mesh: &Mesh,
        photo: &RgbImage,
        angle_deg: f64,
        background: [u8; 4],
    ) -> NovelPicture {
        let camera = Camera {
            intrinsics: self.at_pose.camera.intrinsics,
            pose: self.turned_pose(angle_deg),
        };
        let view = self.renderer.render(mesh, &camera);
        let at_pose = &self.at_pose;
        let (w, h) = (view.width as usize, view.height as usize);
        let k = camera.intrinsics;
        let seen = Camera {
            intrinsics: k,
            pose: at_pose.camera.pose,
        };
        let mut out = NovelPicture {
            rgba: Vec::with_capacity(w * h * 4),
            textured: 0,
            hidden: 0,
        };
        for y in 0..h {
            for x in 0..w {
                let f = view.face[y * w + x];
                if f == NO_FACE {
                    out.rgba.extend_from_slice(&background);
                    continue;
                }
                // The surface point under the pixel centre, in the model frame.
                let inv_z = view.inv_depth_of(f, x as u32, y as u32);
                let colour = (inv_z > 0.0)
                    .then(|| {
                        let x_cam = k.back_project(
                            &Intrinsics::pixel_centre(x as u32, y as u32),
                            1.0 / inv_z,
                        );
                        let x_model = camera.pose.unapply(&x_cam);
                        photo_colour(at_pose, &seen, f, &x_model, photo)
                    })
                    .flatten();
                match colour {
                    Some(rgb) => {
                        out.textured += 1;
                        out.rgba.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
                    }
                    None => {
                        out.hidden += 1;
                        let n = view.facing_normal(f);
                        let g = (255.0 * (0.2 + 0.45 * n[2].abs())) as u8;
                        out.rgba.extend_from_slice(&[g, g, g, 255]);
                    }
                }
            }
        }
        out
    }
}

/// The photo's colour of model point `x_model` (on triangle `face`) when the render `r` at the
/// detected pose (camera `seen`) shows it, else `None`.
fn photo_colour(
    r: &Render,
    seen: &Camera,
    face: u32,
    x_model: &Point3,
    photo: &RgbImage,
) -> Option<[u8; 3]> {
    let x_cam = seen.pose.apply(x_model);
    let uv = seen.intrinsics.project(&x_cam)?;
    if !(uv.x >= 0.0 && uv.y >= 0.0) {
        return None;
    }
    let (px, py) = (uv.x as u32, uv.y as u32);
    let there = r.face_at(px, py)?;
    if there != face {
        // Another triangle in front, or the neighbour of a quad: compare inverse depths along the
        // same ray (the visible triangle's plane at the exact projection).
        let [a, b, c] = *r.planes.get(there as usize)?;
        let p = seen.intrinsics.principal();
        let visible = a * (uv.x - p.x) + b * (uv.y - p.y) + c;
        let mine = 1.0 / x_cam.z;
        if !visible.is_finite() || (visible - mine).abs() > SAME_SURFACE * mine {
            return None;
        }
    }
    bilinear(photo, &uv)
}

/// The photo's colour at image point `uv` (pixel centres at k + 0.5), bilinear between the four
/// nearest pixel centres (clamped at the border); `None` outside the image.
fn bilinear(photo: &RgbImage, uv: &Point2) -> Option<[u8; 3]> {
    let (w, h) = (photo.width(), photo.height());
    if !(uv.x >= 0.0 && uv.y >= 0.0 && uv.x < w as f64 && uv.y < h as f64) {
        return None;
    }
    let (fx, fy) = ((uv.x - 0.5).max(0.0), (uv.y - 0.5).max(0.0));
    let (x0, y0) = ((fx as u32).min(w - 1), (fy as u32).min(h - 1));
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (ax, ay) = (fx - x0 as f64, fy - y0 as f64);
    let p = |x: u32, y: u32, c: usize| f64::from(photo.get_pixel(x, y)[c]);
    Some(std::array::from_fn(|c| {
        let top = p(x0, y0, c) * (1.0 - ax) + p(x1, y0, c) * ax;
        let bottom = p(x0, y1, c) * (1.0 - ax) + p(x1, y1, c) * ax;
        (top * (1.0 - ay) + bottom * ay).round().clamp(0.0, 255.0) as u8
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Orbit;

    /// A photo whose every pixel is distinct (so a texture that comes from the wrong place shows).
    fn photo(w: u32, h: u32) -> RgbImage {
        RgbImage::from_fn(w, h, |x, y| {
            image::Rgb([
                (x * 7 % 256) as u8,
                (y * 5 % 256) as u8,
                ((x * 3 + y * 11) % 256) as u8,
            ])
        })
    }

    fn cube() -> Mesh {
        let mut b = crate::model::shapes::PartsBuilder::new();
        b.part(
            "cube",
            [crate::model::shapes::cuboid(
                Point3::new(-0.5, 0.0, -0.5),
                Point3::new(0.5, 1.0, 0.5),
            )],
        );
        b.build().expect("a valid cube")
    }

    fn camera(mesh: &Mesh, azimuth_deg: f64, elevation_deg: f64) -> Camera {
        let target = mesh.bounds().centre();
        let pose = ModelToCamera::look_at(&Orbit {
            elevation_deg,
            azimuth_deg,
            roll_deg: 0.0,
            distance_m: 4.0,
            target,
        });
        Camera {
            intrinsics: Intrinsics::new(400.0, 200, 160).expect("valid"),
            pose,
        }
    }

    #[test]
    fn turning_keeps_the_centre_and_turns_about_model_up() {
        let pose = ModelToCamera::look_at(&Orbit {
            elevation_deg: 25.0,
            azimuth_deg: 10.0,
            roll_deg: 3.0,
            distance_m: 3.0,
            target: Point3::origin(),
        });
        let c = Point3::new(0.2, 0.4, -0.1);
        let turned = turned_about_vertical(&pose, &c, 90.0);
        assert!(
            (turned.apply(&c) - pose.apply(&c)).norm() < 1e-12,
            "the centre stays put"
        );
        // Model +Z (from the centre) goes to where +X was: a right-handed turn about +Y.
        let z = turned.apply(&(c + Vector3::z()));
        let x = pose.apply(&(c + Vector3::x()));
        assert!((z - x).norm() < 1e-12, "{z:?} vs {x:?}");
        // Points on the axis stay put.
        let up = c + Vector3::new(0.0, 0.7, 0.0);
        assert!((turned.apply(&up) - pose.apply(&up)).norm() < 1e-12);
        assert_eq!(
            turned_about_vertical(&pose, &c, 0.0).apply(&up),
            pose.apply(&up)
        );
    }

    #[test]
    fn unturned_the_texture_is_the_photo_under_the_mask() {
        let mesh = cube();
        for (az, el) in [(30.0, 20.0), (-65.0, 40.0), (0.0, 0.0)] {
            let cam = camera(&mesh, az, el);
            let img = photo(200, 160);
            let mut nv = NovelView::new(&mesh, &cam);
            let pic = nv.picture(&mesh, &img, 0.0, [0, 0, 0, 0]);
            let mask = nv.at_pose().mask();
            assert_eq!(pic.rgba.len(), 200 * 160 * 4);
            assert_eq!(
                pic.hidden, 0,
                "at the detected pose the photo shows every visible point (view {az}, {el})"
            );
            assert_eq!(pic.textured, mask.area());
            let mut worst = 0;
            for (i, p) in pic.rgba.chunks_exact(4).enumerate() {
                if mask.data[i] == 0 {
                    assert_eq!(p, [0, 0, 0, 0]);
                    continue;
                }
                let q = img.get_pixel(i as u32 % 200, i as u32 / 200);
                for c in 0..3 {
                    worst = worst.max((i32::from(p[c]) - i32::from(q[c])).abs());
                }
            }
            assert!(
                worst <= 1,
                "the texture differs from the photo by {worst} levels (view {az}, {el})"
            );
        }
    }

    #[test]
    fn a_face_the_photo_does_not_show_is_grey() {
        // Head-on at the +Z face: the photo shows only that face. Turned by 45°, the +Z face and the
        // −X face (turned towards the camera) are both in view: the first textured, the second grey.
        let mesh = cube();
        let cam = camera(&mesh, 0.0, 0.0);
        let img = photo(200, 160);
        let mut nv = NovelView::new(&mesh, &cam);
        let pic = nv.picture(&mesh, &img, 45.0, [0, 0, 0, 0]);
        assert!(
            pic.textured > 500 && pic.hidden > 500,
            "textured {} hidden {}",
            pic.textured,
            pic.hidden
        );
        // Turned by 90° the camera sees only the −X face, which the photo never showed.
        let side = nv.picture(&mesh, &img, 90.0, [0, 0, 0, 0]);
        assert!(side.hidden > 1000, "hidden {}", side.hidden);
        assert!(
            side.textured * 50 < side.hidden,
            "only edge slivers may be textured: {} of {}",
            side.textured,
            side.hidden
        );
        let grey = side
            .rgba
            .chunks_exact(4)
            .filter(|p| p[3] == 255 && p[0] == p[1] && p[1] == p[2])
            .count();
        assert!(grey >= side.hidden);
    }
}
