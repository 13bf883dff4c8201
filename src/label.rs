//! The labelling tool's core (the paper's Fig. 4): pick 3D points on the model, fit the pose to
//! clicked 2D↔3D pairs, and read and write the labelled ground truth.
//!
//! - [`pick`]: the 3D surface point under a pixel of a model view, from the render's face ids and an
//!   exact ray–triangle-plane intersection, snapped to a visible interest point or vertex nearby.
//! - [`fit_pose`]: the pose (and the focal length when it is not known) from the pairs: PnP
//!   ([`crate::geometry::pnp`]: P3P on a spread triplet, then Levenberg–Marquardt on Eq. 4's point
//!   term over all pairs), with each pair's reprojection residual in pixels. The paper's authors
//!   report that 5 pairs usually suffice; 4 are the minimum with a known f, 5 without.
//! - [`write_label`] / [`read_label`]: docs/METHOD.md's ground-truth JSON, with the clicked pairs kept
//!   beside the objects under a `"label"` key (which the ground-truth reader ignores), so a labelled
//!   file is both a ground truth for `finepose eval` and a session to go on with.
//!
//! Pixels are those of the working image ([`crate::image::decode::Photo`]) in the core's functions;
//! files carry the original photo's pixels, and the readers and writers convert with its `scale`.
//! The pose contract is [`crate::geometry::camera`]'s.
//!
//! Length: about 520 lines of code and its tests after them.

use crate::detection::{BBox, MAX_MAGNITUDE};
use crate::eval::contract::{
    EvalError, GroundTruth, GtObject, read_ground_truth, write_ground_truth,
};
use crate::geometry::camera::{Camera, CameraError, Intrinsics, ModelToCamera};
use crate::geometry::lm::{PointMatch, Robust};
use crate::geometry::pnp::{FocalRange, PoseError, solve_pnp, solve_pnp_unknown_focal};
use crate::geometry::{Point2, Point3, Real};
use crate::model::mesh::Mesh;
use crate::render::{Render, Renderer};

/// Pairs needed for a pose with a known focal length (P3P + one to choose among its solutions).
pub const MIN_PAIRS_KNOWN_FOCAL: usize = 4;
/// Pairs needed for a pose with an unknown focal length (7 unknowns; 4 pairs give 8 equations but
/// leave the focal length poorly fixed, so the tool asks for one more).
pub const MIN_PAIRS_UNKNOWN_FOCAL: usize = 5;

/// Why a labelling step failed. Each message is a sentence for the page.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LabelError {
    /// Fewer complete pairs than the fit needs.
    #[error("the pose needs at least {need} complete pairs with {} focal length, and {got} are placed", if *.focal_known { "a known" } else { "an unknown" })]
    TooFewPairs {
        /// Complete pairs given.
        got: usize,
        /// Pairs needed.
        need: usize,
        /// Whether the focal length was given.
        focal_known: bool,
    },
    /// The solver failed (degenerate pairs, no pose in front of the camera, ...).
    #[error("the pairs do not give a pose: {0}")]
    Pose(#[from] PoseError),
    /// The focal length or image size is unusable.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// The model is not in the picture at the pose, so there is no box to write.
    #[error("the model is not in the picture at this pose, so there is nothing to write")]
    OffImage,
    /// A file could not be read or written as ground truth.
    #[error(transparent)]
    File(#[from] EvalError),
    /// The `"label"` part of a file is malformed.
    #[error("{file}: the clicked pairs cannot be read: {message}")]
    Pairs {
        /// The file's name.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// The file is for another image size or holds no object of this model.
    #[error("{file}: {message}")]
    Mismatch {
        /// The file's name.
        file: String,
        /// What does not match.
        message: String,
    },
}

/// A fitted pose and how well each pair agrees with it.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The model-to-camera pose.
    pub pose: ModelToCamera,
    /// Focal length, working pixels (the given one when it was known).
    pub focal_px: Real,
    /// Per pair, in the order given: the distance between the projected 3D point and the clicked
    /// pixel, working pixels (Eq. 4, first term, per pair).
    pub residuals_px: Vec<Real>,
    /// Root-mean-square of the residuals, pixels.
    pub rms_px: Real,
}

/// The pose from clicked pairs in an image of `width` × `height` working pixels; `focal_px` is the
/// known focal length (working pixels) or `None` to estimate it in [`FocalRange::for_image`].
///
/// Plain least squares, not a robust loss: a wrong pair should show as a large residual for the user
/// to fix, not be silently discounted.
pub fn fit_pose(
    pairs: &[PointMatch],
    width: u32,
    height: u32,
    focal_px: Option<Real>,
) -> Result<Fit, LabelError> {
    let need = if focal_px.is_some() {
        MIN_PAIRS_KNOWN_FOCAL
    } else {
        MIN_PAIRS_UNKNOWN_FOCAL
    };
    if pairs.len() < need {
        return Err(LabelError::TooFewPairs {
            got: pairs.len(),
            need,
            focal_known: focal_px.is_some(),
        });
    }
    let solution = match focal_px {
        Some(f) => solve_pnp(pairs, &Intrinsics::new(f, width, height)?, Robust::None)?,
        None => {
            Intrinsics::new(1.0, width, height)?;
            solve_pnp_unknown_focal(
                pairs,
                width,
                height,
                &FocalRange::for_image(width, height),
                Robust::None,
            )?
        }
    };
    let k = Intrinsics::new(solution.focal_px, width, height)?;
    let residuals_px: Vec<Real> = pairs
        .iter()
        .map(|p| {
            k.project(&solution.pose.apply(&p.model_xyz))
                .map_or(Real::INFINITY, |uv| (uv - p.pixel).norm())
        })
        .collect();
    let rms_px = (residuals_px.iter().map(|r| r * r).sum::<Real>() / pairs.len() as Real).sqrt();
    Ok(Fit {
        pose: solution.pose,
        focal_px: solution.focal_px,
        residuals_px,
        rms_px,
    })
}

/// How [`pick`] chooses a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PickOptions {
    /// Snap to a visible interest point, else a visible vertex, whose projection is this close to the
    /// pixel, pixels; 0 turns snapping off. Default: 8.
    pub snap_radius_px: Real,
    /// A point counts as visible when the render's depth near its projection is not nearer than its
    /// own depth by more than this fraction. Default: 0.01.
    pub visibility_tol: Real,
}

impl Default for PickOptions {
    fn default() -> Self {
        Self {
            snap_radius_px: 8.0,
            visibility_tol: 0.01,
        }
    }
}

impl PickOptions {
    /// The snapping radius in pixels (0: no snapping). Default: 8.
    #[must_use]
    pub fn snap_radius_px(mut self, r: Real) -> Self {
        self.snap_radius_px = r;
        self
    }
}

/// What a picked point is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Snap {
    /// The surface under the pixel (no snap target near).
    Surface,
    /// Interest point `i` of the list given to [`pick`].
    Interest(usize),
    /// Mesh vertex `i`.
    Vertex(usize),
}

/// A picked 3D point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Picked {
    /// The point, model frame (metres).
    pub point: Point3,
    /// Where it came from.
    pub snap: Snap,
}

/// Whether a model point is visible in `render` (of the same mesh): its projection falls in the
/// render and the depth at some pixel of its 3 × 3 neighbourhood is not nearer than its own by more
/// than `rel_tol` of it (points on a silhouette see the background next to them).
fn visible(render: &Render, x_model: &Point3, rel_tol: Real) -> Option<Point2> {
    let cam = &render.camera;
    let pc = cam.pose.apply(x_model);
    let uv = cam.intrinsics.project(&pc)?;
    let (x, y) = (
        uv.x.floor() as i64 - render.origin[0] as i64,
        uv.y.floor() as i64 - render.origin[1] as i64,
    );
    let seen = (-1..=1).any(|dy: i64| {
        (-1..=1).any(|dx: i64| {
            let (xx, yy) = (x + dx, y + dy);
            if xx < 0 || yy < 0 || xx >= render.width as i64 || yy >= render.height as i64 {
                return false;
            }
            render.depth[yy as usize * render.width as usize + xx as usize] as Real
                >= pc.z * (1.0 - rel_tol)
        })
    });
    seen.then_some(uv)
}

/// The nearest visible point of `points` projecting within `radius` pixels of `pixel`.
fn nearest_visible<'a>(
    points: impl Iterator<Item = &'a Point3>,
    render: &Render,
    pixel: &Point2,
    radius: Real,
    tol: Real,
) -> Option<usize> {
    let mut best: Option<(usize, Real)> = None;
    for (i, p) in points.enumerate() {
        let Some(uv) = visible(render, p, tol) else {
            continue;
        };
        let d = (uv - pixel).norm();
        if d <= radius && best.is_none_or(|(_, b)| d < b) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

/// The 3D point of `mesh` under `pixel` (image pixels, continuous) of `render`, which must be a render
/// of `mesh`: a visible interest point of `interest` near the pixel, else a visible vertex near it,
/// else the surface point where the pixel's ray meets the triangle drawn there; `None` when the pixel
/// shows no surface and no snap target is near.
pub fn pick(
    mesh: &Mesh,
    interest: &[Point3],
    render: &Render,
    pixel: &Point2,
    o: &PickOptions,
) -> Option<Picked> {
    if !(pixel.x.is_finite() && pixel.y.is_finite()) {
        return None;
    }
    if o.snap_radius_px > 0.0 {
        if let Some(i) = nearest_visible(
            interest.iter(),
            render,
            pixel,
            o.snap_radius_px,
            o.visibility_tol,
        ) {
            return Some(Picked {
                point: interest[i],
                snap: Snap::Interest(i),
            });
        }
        if let Some(i) = nearest_visible(
            mesh.positions().iter(),
            render,
            pixel,
            o.snap_radius_px,
            o.visibility_tol,
        ) {
            return Some(Picked {
                point: mesh.positions()[i],
                snap: Snap::Vertex(i),
            });
        }
    }
    let (px, py) = (
        pixel.x.floor() - render.origin[0] as Real,
        pixel.y.floor() - render.origin[1] as Real,
    );
    if px < 0.0 || py < 0.0 {
        return None;
    }
    let face = render.face_at(px as u32, py as u32)?;
    if face as usize >= mesh.triangles().len() {
        return None; // `render` is of another mesh
    }
    let cam = &render.camera;
    let [a, b, c] = mesh
        .triangle(face as usize)
        .map(|v| cam.pose.apply(&v).coords);
    // The ray X = s·d through the pixel meets the triangle's plane n·X = n·a at s = n·a / n·d.
    let n = (b - a).cross(&(c - a));
    let d = cam.intrinsics.ray(pixel);
    let nd = n.dot(&d);
    let s = n.dot(&a) / nd;
    if !(nd != 0.0 && s.is_finite() && s > 0.0) {
        return None;
    }
    Some(Picked {
        point: cam.pose.unapply(&Point3::from(d * s)),
        snap: Snap::Surface,
    })
}

/// [`pick`] on a fresh render of `mesh` by `camera`.
pub fn pick_at(
    mesh: &Mesh,
    interest: &[Point3],
    camera: &Camera,
    pixel: &Point2,
    o: &PickOptions,
) -> Option<Picked> {
    let mut renderer = Renderer::new();
    let render = renderer.render(mesh, camera);
    pick(mesh, interest, render, pixel, o)
}

/// A labelled image: the ground truth of one object and the pairs it was fitted to.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// The ground truth (original photo pixels), one object.
    pub truth: GroundTruth,
    /// The clicked pairs, original photo pixels (empty for a plain ground-truth file).
    pub pairs: Vec<PointMatch>,
    /// Whether the focal length was given rather than estimated.
    pub focal_known: bool,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct RawPair {
    /// The model point, metres.
    #[serde(rename = "X")]
    x_model: [Real; 3],
    /// The clicked pixel, original photo pixels.
    x: [Real; 2],
    /// The pair's residual at the written pose, original pixels (informative; not read back).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    residual_px: Option<Real>,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct RawLabel {
    focal_known: bool,
    pairs: Vec<RawPair>,
}

/// The photo a label belongs to: its file name, original size, and working pixels per original pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct PhotoFrame {
    /// The image's file name, e.g. `0001.png`.
    pub image: String,
    /// Original width, pixels.
    pub width: u32,
    /// Original height, pixels.
    pub height: u32,
    /// Working pixels per original pixel (≤ 1).
    pub scale: Real,
}

/// The ground-truth JSON of docs/METHOD.md for `model` (its file name) at `pose` with focal length
/// `focal_px` in a working image `working` (width, height), and the pairs (working pixels) under
/// `"label"`. The box is that of the rendered model, in original pixels; `visible_fraction` is 1
/// (the tool does not mark occluders).
#[allow(clippy::too_many_arguments)]
pub fn write_label(
    mesh: &Mesh,
    model: &str,
    frame: &PhotoFrame,
    working: (u32, u32),
    pose: &ModelToCamera,
    focal_px: Real,
    pairs: &[PointMatch],
    focal_known: bool,
) -> Result<String, LabelError> {
    let s = if frame.scale > 0.0 && frame.scale.is_finite() {
        frame.scale
    } else {
        1.0
    };
    let k = Intrinsics::new(focal_px, working.0, working.1)?;
    let camera = Camera {
        intrinsics: k,
        pose: *pose,
    };
    let render = crate::render::render(mesh, &camera);
    let [x0, y0, x1, y1] = render.image_bbox().ok_or(LabelError::OffImage)?;
    let bbox =
        BBox::from_array([x0, y0, x1, y1].map(|v| v as Real / s)).ok_or(LabelError::OffImage)?;
    let truth = GroundTruth {
        image: frame.image.clone(),
        width: frame.width,
        height: frame.height,
        objects: vec![GtObject {
            model: model.to_owned(),
            pose: *pose,
            focal_px: focal_px / s,
            bbox,
            visible_fraction: 1.0,
        }],
    };
    let text = write_ground_truth(&truth)?;
    let mut value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| LabelError::Pairs {
            file: frame.image.clone(),
            message: e.to_string(),
        })?;
    let raw_pairs = pairs
        .iter()
        .map(|p| {
            let residual = k
                .project(&pose.apply(&p.model_xyz))
                .map(|uv| (uv - p.pixel).norm() / s)
                .filter(|r| r.is_finite());
            RawPair {
                x_model: [p.model_xyz.x, p.model_xyz.y, p.model_xyz.z],
                x: [p.pixel.x / s, p.pixel.y / s],
                residual_px: residual,
            }
        })
        .collect();
    let label = serde_json::to_value(RawLabel {
        focal_known,
        pairs: raw_pairs,
    })
    .map_err(|e| LabelError::Pairs {
        file: frame.image.clone(),
        message: e.to_string(),
    })?;
    if let serde_json::Value::Object(map) = &mut value {
        map.insert("label".to_owned(), label);
    }
    serde_json::to_string_pretty(&value).map_err(|e| LabelError::Pairs {
        file: frame.image.clone(),
        message: e.to_string(),
    })
}

/// Reads a ground-truth file (with or without `"label"`), keeps the object of `model` (or the only
/// object), checks it is for a photo of `frame`'s size, and returns it with its pairs converted to
/// working pixels (`frame.scale`). The object's focal length stays in original pixels.
pub fn read_label(
    bytes: &[u8],
    file_name: &str,
    model: &str,
    frame: &PhotoFrame,
) -> Result<Label, LabelError> {
    let mut truth = read_ground_truth(bytes, file_name)?;
    let mismatch = |message: String| LabelError::Mismatch {
        file: file_name.to_owned(),
        message,
    };
    if (truth.width, truth.height) != (frame.width, frame.height) {
        return Err(mismatch(format!(
            "it is the ground truth of a {} × {} image, but the photo is {} × {}",
            truth.width, truth.height, frame.width, frame.height
        )));
    }
    let object = match truth.objects.iter().position(|o| o.model == model) {
        Some(i) => truth.objects.swap_remove(i),
        None if truth.objects.len() == 1 => truth.objects.remove(0),
        None => {
            return Err(mismatch(format!(
                "it holds {} objects and none of the model {model}",
                truth.objects.len()
            )));
        }
    };
    truth.objects = vec![object];
    let value: serde_json::Value =
        serde_json::from_slice(bytes).map_err(|e| LabelError::Pairs {
            file: file_name.to_owned(),
            message: e.to_string(),
        })?;
    let Some(raw) = value.get("label") else {
        return Ok(Label {
            truth,
            pairs: Vec::new(),
            focal_known: false,
        });
    };
    let raw: RawLabel = serde_json::from_value(raw.clone()).map_err(|e| LabelError::Pairs {
        file: file_name.to_owned(),
        message: e.to_string(),
    })?;
    let s = if frame.scale > 0.0 && frame.scale.is_finite() {
        frame.scale
    } else {
        1.0
    };
    let mut pairs = Vec::with_capacity(raw.pairs.len());
    for (i, p) in raw.pairs.iter().enumerate() {
        if !p
            .x_model
            .iter()
            .chain(&p.x)
            .all(|v| v.is_finite() && v.abs() <= MAX_MAGNITUDE)
        {
            return Err(LabelError::Pairs {
                file: file_name.to_owned(),
                message: format!("pair {} holds a NaN, infinite or huge number", i + 1),
            });
        }
        pairs.push(PointMatch {
            model_xyz: Point3::from(p.x_model),
            pixel: Point2::new(p.x[0] * s, p.x[1] * s),
        });
    }
    Ok(Label {
        truth,
        pairs,
        focal_known: raw.focal_known,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::scenes::fixture::catalog_scene;
    use crate::geometry::pose_error::pose_error;
    use crate::model::edges::MeshEdges;
    use crate::model::interest::{InterestOptions, interest_points};

    /// Pairs of visible interest points of a clean catalog scene, clicked exactly at their true
    /// projections (working pixels = scene pixels).
    fn scene_pairs(name: &str, index: u64) -> (Mesh, crate::eval::scenes::Scene, Vec<PointMatch>) {
        let (mesh, scene) = catalog_scene(name, 9, index).expect("catalog scene");
        let o = &scene.object;
        let (w, h) = scene.image.dimensions();
        let camera = Camera {
            intrinsics: Intrinsics::new(o.focal_px, w, h).unwrap(),
            pose: o.pose,
        };
        let render = crate::render::render(&mesh, &camera);
        let edges = MeshEdges::new(&mesh);
        let pairs = interest_points(&mesh, &edges, &InterestOptions::default())
            .iter()
            .filter_map(|p| {
                visible(&render, &p.position, 0.01).map(|uv| PointMatch {
                    model_xyz: p.position,
                    pixel: uv,
                })
            })
            .collect();
        (mesh, scene, pairs)
    }

    #[test]
    fn exact_pairs_give_the_true_pose_with_known_and_unknown_focal() {
        for (name, index) in [("lack", 0), ("billy", 1), ("kallax", 2), ("micke", 3)] {
            let (mesh, scene, pairs) = scene_pairs(name, index);
            let (w, h) = scene.image.dimensions();
            let truth = &scene.object;
            assert!(
                pairs.len() >= 6,
                "{name}: {} visible interest points",
                pairs.len()
            );
            // The fewest pairs the tool accepts, and eight.
            for (n, focal) in [
                (4, Some(truth.focal_px)),
                (8, Some(truth.focal_px)),
                (5, None),
                (8, None),
            ] {
                let used = &pairs[..n.min(pairs.len())];
                let fit = fit_pose(used, w, h, focal)
                    .unwrap_or_else(|e| panic!("{name} {n} {focal:?}: {e}"));
                let err = pose_error(mesh.positions(), &fit.pose, &truth.pose);
                assert!(
                    err < 0.01,
                    "{name} with {n} pairs, focal {focal:?}: Eq. 9 = {err}"
                );
                assert!(
                    fit.rms_px < 1e-3 && fit.residuals_px.len() == used.len(),
                    "{name}: rms {}",
                    fit.rms_px
                );
                if focal.is_none() {
                    assert!(
                        (fit.focal_px - truth.focal_px).abs() / truth.focal_px < 1e-3,
                        "{name}: f {} vs {}",
                        fit.focal_px,
                        truth.focal_px
                    );
                }
            }
        }
    }

    #[test]
    fn noisy_clicks_still_give_a_close_pose_and_show_a_wrong_pair() {
        let (mesh, scene, mut pairs) = scene_pairs("kallax", 4);
        let (w, h) = scene.image.dimensions();
        let mut rng = crate::rng::Pcg32::new(3, 0);
        pairs.truncate(8);
        for p in &mut pairs {
            p.pixel +=
                crate::geometry::Vector2::new(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
        }
        let fit = fit_pose(&pairs, w, h, None).expect("fit");
        let err = pose_error(mesh.positions(), &fit.pose, &scene.object.pose);
        assert!(err < 0.01, "half-pixel clicks, unknown f: Eq. 9 = {err}");
        // A pair clicked 30 px off stands out in the residuals.
        pairs[3].pixel.x += 30.0;
        let fit = fit_pose(&pairs, w, h, Some(scene.object.focal_px)).expect("fit");
        let worst = (0..pairs.len())
            .max_by(|&a, &b| fit.residuals_px[a].total_cmp(&fit.residuals_px[b]))
            .unwrap();
        assert_eq!(worst, 3, "residuals {:?}", fit.residuals_px);
    }

    #[test]
    fn too_few_or_degenerate_pairs_are_typed_errors() {
        let (_, scene, pairs) = scene_pairs("lack", 0);
        let (w, h) = scene.image.dimensions();
        assert_eq!(
            fit_pose(&pairs[..3], w, h, Some(800.0)),
            Err(LabelError::TooFewPairs {
                got: 3,
                need: 4,
                focal_known: true
            })
        );
        assert_eq!(
            fit_pose(&pairs[..4], w, h, None),
            Err(LabelError::TooFewPairs {
                got: 4,
                need: 5,
                focal_known: false
            })
        );
        let e = fit_pose(&pairs[..3], w, h, None).unwrap_err().to_string();
        assert!(e.contains("at least 5") && e.contains("unknown"), "{e}");
        let same = vec![pairs[0]; 5];
        assert!(matches!(
            fit_pose(&same, w, h, Some(800.0)),
            Err(LabelError::Pose(PoseError::Degenerate))
        ));
        assert!(matches!(
            fit_pose(&pairs, w, h, Some(-1.0)),
            Err(LabelError::Camera(_))
        ));
    }

    #[test]
    fn picking_a_projected_vertex_gives_it_back() {
        let (mesh, scene) = catalog_scene("billy", 9, 5).expect("scene");
        let o = &scene.object;
        let (w, h) = scene.image.dimensions();
        let camera = Camera {
            intrinsics: Intrinsics::new(o.focal_px, w, h).unwrap(),
            pose: o.pose,
        };
        let render = crate::render::render(&mesh, &camera);
        let interest: Vec<Point3> =
            interest_points(&mesh, &MeshEdges::new(&mesh), &InterestOptions::default())
                .iter()
                .map(|p| p.position)
                .collect();
        let mut checked = 0;
        for (i, v) in mesh.positions().iter().enumerate().step_by(2) {
            let Some(uv) = visible(&render, v, 0.01) else {
                continue;
            };
            // Clicked exactly on its projection, snapping to vertices only (no interest points):
            // the vertex itself (or a split copy at the same position).
            let picked = pick(&mesh, &[], &render, &uv, &PickOptions::default()).expect("a pick");
            assert!(
                matches!(picked.snap, Snap::Vertex(_)),
                "vertex {i}: {:?}",
                picked.snap
            );
            assert!(
                (picked.point - v).norm() < 1e-12,
                "vertex {i}: {:?} vs {v:?}",
                picked.point
            );
            // Clicked 2 px off: a visible vertex within the snap radius of the click.
            let off = uv + crate::geometry::Vector2::new(1.5, -1.0);
            let picked = pick(&mesh, &[], &render, &off, &PickOptions::default()).expect("a pick");
            let back = camera.project(&picked.point).unwrap();
            assert!(
                (back - off).norm() <= PickOptions::default().snap_radius_px + 1e-9,
                "vertex {i}"
            );
            checked += 1;
        }
        assert!(checked > 10, "{checked} vertices checked");
        // Interest points win over vertices; snapping off gives the surface point under the pixel.
        for (i, p) in interest.iter().enumerate() {
            let Some(uv) = visible(&render, p, 0.01) else {
                continue;
            };
            let picked =
                pick(&mesh, &interest, &render, &uv, &PickOptions::default()).expect("a pick");
            assert_eq!(picked.snap, Snap::Interest(i));
            assert_eq!(picked.point, *p);
        }
        let mut surface = 0;
        for y in (5..h).step_by(23) {
            for x in (5..w).step_by(29) {
                let px = Intrinsics::pixel_centre(x, y);
                let Some(picked) = pick(
                    &mesh,
                    &interest,
                    &render,
                    &px,
                    &PickOptions::default().snap_radius_px(0.0),
                ) else {
                    assert!(
                        render.face_at(x, y).is_none(),
                        "a covered pixel gives a pick"
                    );
                    continue;
                };
                assert_eq!(picked.snap, Snap::Surface);
                // The surface point lies on the pixel's ray at the depth the rasterizer drew there.
                let back = camera.project(&picked.point).unwrap();
                assert!((back - px).norm() < 1e-6, "{back:?} vs {px:?}");
                let z = camera.pose.apply(&picked.point).z;
                let depth = render.depth_at(x, y).unwrap() as Real;
                assert!((z - depth).abs() < 1e-5 * depth, "z {z} vs depth {depth}");
                surface += 1;
            }
        }
        assert!(surface > 20, "{surface} surface picks");
        // A render of another mesh gives no point rather than a panic.
        let small = Mesh::new(
            vec![
                Point3::origin(),
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(0.0, 1.0, 0.0),
            ],
            vec![[0, 1, 2]],
            vec![],
            vec![],
        )
        .unwrap();
        let covered = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .find(|&(x, y)| render.face_at(x, y).is_some_and(|f| f >= 1));
        let (x, y) = covered.expect("a pixel showing a triangle other than the first");
        assert!(
            pick(
                &small,
                &[],
                &render,
                &Intrinsics::pixel_centre(x, y),
                &PickOptions::default().snap_radius_px(0.0)
            )
            .is_none()
        );
        // The convenience form renders first.
        let p0 = pick_at(
            &mesh,
            &interest,
            &camera,
            &Point2::new(-5.0, -5.0),
            &PickOptions::default(),
        );
        assert!(p0.is_none());
    }

    #[test]
    fn a_hidden_vertex_is_not_snapped_to() {
        // LACK from above: the bottom corners of the legs are hidden behind the top at a steep view.
        let mesh = crate::model::catalog::by_name("lack").unwrap().mesh;
        let k = Intrinsics::new(800.0, 640, 480).unwrap();
        let pose = ModelToCamera::look_at(&crate::Orbit {
            elevation_deg: 80.0,
            azimuth_deg: 10.0,
            distance_m: 2.5,
            target: mesh.bounds().centre(),
            ..Default::default()
        });
        let camera = Camera {
            intrinsics: k,
            pose,
        };
        let render = crate::render::render(&mesh, &camera);
        let hidden: Vec<&Point3> = mesh
            .positions()
            .iter()
            .filter(|v| v.y < 0.01 && visible(&render, v, 0.01).is_none())
            .collect();
        assert!(!hidden.is_empty());
        for v in hidden {
            let uv = camera.project(v).unwrap();
            if let Some(p) = pick(&mesh, &[], &render, &uv, &PickOptions::default()) {
                assert!(
                    camera.pose.apply(&p.point).z < camera.pose.apply(v).z - 0.05,
                    "picked a hidden point"
                );
            }
        }
    }

    #[test]
    fn a_label_round_trips_and_reads_as_ground_truth() {
        let (mesh, scene, pairs) = scene_pairs("kallax", 6);
        let (w, h) = scene.image.dimensions();
        let fit = fit_pose(&pairs[..6], w, h, None).expect("fit");
        // A photo shown at half size: files carry original pixels.
        let frame = PhotoFrame {
            image: "0006.png".into(),
            width: w * 2,
            height: h * 2,
            scale: 0.5,
        };
        let text = write_label(
            &mesh,
            "kallax.glb",
            &frame,
            (w, h),
            &fit.pose,
            fit.focal_px,
            &pairs[..6],
            false,
        )
        .expect("writes");
        let gt = read_ground_truth(text.as_bytes(), "0006.json").expect("a ground truth");
        assert_eq!((gt.width, gt.height), (w * 2, h * 2));
        assert!((gt.objects[0].focal_px - fit.focal_px * 2.0).abs() < 1e-9);
        let b = scene.object.bbox;
        let got = gt.objects[0].bbox.to_array();
        for i in 0..4 {
            assert!(
                (got[i] - 2.0 * b[i]).abs() <= 2.0 * 1.0 + 1e-9,
                "bbox {got:?} vs 2 × {b:?}"
            );
        }
        let back = read_label(text.as_bytes(), "0006.json", "kallax.glb", &frame).expect("reads");
        assert!(!back.focal_known);
        assert_eq!(back.pairs.len(), 6);
        for (a, b) in back.pairs.iter().zip(&pairs) {
            // serde_json reads floats to within an ulp (no `float_roundtrip`), hence a tolerance.
            assert!(
                (a.pixel - b.pixel).norm() < 1e-9 && (a.model_xyz - b.model_xyz).norm() < 1e-12
            );
        }
        assert_eq!(back.truth.objects[0].pose, gt.objects[0].pose);
        // Wrong size and wrong model are refused with a sentence.
        let other = PhotoFrame {
            width: 100,
            ..frame.clone()
        };
        assert!(
            read_label(text.as_bytes(), "0006.json", "kallax.glb", &other)
                .unwrap_err()
                .to_string()
                .contains("100")
        );
        // A plain ground truth (no pairs) reads too.
        let plain = write_ground_truth(&gt).unwrap();
        let l =
            read_label(plain.as_bytes(), "g.json", "other.glb", &frame).expect("the only object");
        assert!(l.pairs.is_empty());
        let bad = text.replace("\"focal_known\": false", "\"focal_known\": 3");
        assert!(matches!(
            read_label(bad.as_bytes(), "b.json", "kallax.glb", &frame),
            Err(LabelError::Pairs { .. })
        ));
    }
}
