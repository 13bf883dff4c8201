//! The labelling tool's exports (the paper's Fig. 4): [`Labeller`] (the shaded model, picking), the
//! pose fitted to clicked pairs ([`fit_pose`]) and the labelled files ([`export_label`],
//! [`import_label`]).

use super::*;

/// The labelling tool (the paper's Fig. 4) for one model: the shaded model view and picking on it.
#[wasm_bindgen]
pub struct Labeller {
    pub(super) renderer: Renderer,
    pub(super) interest: Vec<crate::geometry::Point3>,
    pub(super) shaded: bool,
}

#[derive(Serialize)]
struct PickedJs {
    point: [f64; 3],
    snap: &'static str,
}

#[wasm_bindgen]
impl Labeller {
    /// A labeller for `model`: finds its interest points (the snap targets) once.
    #[wasm_bindgen(constructor)]
    pub fn new(model: &Model) -> Labeller {
        let o = crate::model::interest::InterestOptions::default();
        let interest = crate::model::interest::interest_points(&model.mesh, &model.edges, &o)
            .iter()
            .map(|p| p.position)
            .collect();
        Labeller {
            renderer: Renderer::new(),
            interest,
            shaded: false,
        }
    }

    /// The interest points as `[x, y, z, ...]`, model frame (metres).
    #[wasm_bindgen(js_name = interestPoints)]
    pub fn interest_points(&self) -> Vec<f64> {
        self.interest.iter().flat_map(|p| [p.x, p.y, p.z]).collect()
    }

    /// The model at `pose` (`{R, t, f}`) shaded in an image `width × height`, as RGBA bytes; the
    /// render is kept for [`Labeller::pick`].
    pub fn shade(
        &mut self,
        model: &Model,
        #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
        width: u32,
        height: u32,
    ) -> Result<Vec<u8>, JsError> {
        let cam = camera_of(pose, width, height)?;
        self.shaded = true;
        Ok(crate::render::shaded_rgba(
            self.renderer.render(&model.mesh, &cam),
            [34, 34, 34, 255],
        ))
    }

    /// The model point under pixel (x, y) of the last [`Labeller::shade`] of `model`, snapped to an
    /// interest point or vertex within 8 px when `snap`: `{point: [x, y, z], snap: "interest" |
    /// "vertex" | "surface"}`, or `null` when there is nothing there.
    #[wasm_bindgen(unchecked_return_type = "Picked | null")]
    pub fn pick(&self, model: &Model, x: f64, y: f64, snap: bool) -> Result<JsValue, JsError> {
        if !self.shaded {
            return Ok(JsValue::NULL);
        }
        let mut o = crate::label::PickOptions::default();
        if !snap {
            o = o.snap_radius_px(0.0);
        }
        let pixel = crate::geometry::Point2::new(x, y);
        let Some(p) = crate::label::pick(
            &model.mesh,
            &self.interest,
            self.renderer.last(),
            &pixel,
            &o,
        ) else {
            return Ok(JsValue::NULL);
        };
        let snap = match p.snap {
            crate::label::Snap::Interest(_) => "interest",
            crate::label::Snap::Vertex(_) => "vertex",
            crate::label::Snap::Surface => "surface",
        };
        to_js(&PickedJs {
            point: [p.point.x, p.point.y, p.point.z],
            snap,
        })
    }
}

/// The colours of the LBP view ([`crate::image::views::lbp_colour`]) as `[r, g, b, ...]` for the
/// uniform codes `0..=p` of `p` neighbours, then the non-uniform code `p + 1` (for a legend).
#[wasm_bindgen(js_name = lbpPalette)]
pub fn lbp_palette(p: u32) -> Vec<u8> {
    let p = p.min(16);
    (0..=p as u16 + 1)
        .flat_map(|c| crate::image::views::lbp_colour(c, p))
        .collect()
}

/// Model points `[x, y, z, ...]` projected at `pose` (`{R, t, f}`) in an image `width × height`:
/// `[u, v, ...]` in pixels, NaN for a point behind the camera.
#[wasm_bindgen(js_name = projectPoints)]
pub fn project_points(
    #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
    width: u32,
    height: u32,
    xyz: &[f64],
) -> Result<Vec<f64>, JsError> {
    let cam = camera_of(pose, width, height)?;
    Ok(xyz
        .chunks_exact(3)
        .flat_map(|p| {
            cam.project(&crate::geometry::Point3::new(p[0], p[1], p[2]))
                .map_or([f64::NAN; 2], |uv| [uv.x, uv.y])
        })
        .collect())
}

/// Pairs `[X, Y, Z, u, v, ...]` (model metres, working pixels) as point matches.
fn pairs_of(flat: &[f64]) -> Result<Vec<crate::geometry::lm::PointMatch>, JsError> {
    if flat.len() % 5 != 0 {
        return Err(JsError::new(&format!(
            "the pairs must come as [X, Y, Z, u, v, ...], five numbers each, but {} numbers were given",
            flat.len()
        )));
    }
    Ok(flat
        .chunks_exact(5)
        .map(|c| crate::geometry::lm::PointMatch {
            model_xyz: crate::geometry::Point3::new(c[0], c[1], c[2]),
            pixel: crate::geometry::Point2::new(c[3], c[4]),
        })
        .collect())
}

#[derive(Serialize)]
struct FitJs {
    #[serde(rename = "R")]
    r: [[f64; 3]; 3],
    t: [f64; 3],
    f: f64,
    residuals: Vec<f64>,
    rms: f64,
}

/// The pose from clicked pairs `[X, Y, Z, u, v, ...]` (model metres, working pixels) in an image
/// `width × height`, with the focal length `focal` (working pixels) or estimated when absent:
/// `{R, t, f, residuals, rms}` (residuals per pair in pixels). Fewer than 4 pairs (5 with an
/// unknown focal length) or degenerate pairs throw.
#[wasm_bindgen(js_name = fitPose, unchecked_return_type = "PoseFit")]
pub fn fit_pose(
    pairs: &[f64],
    width: u32,
    height: u32,
    focal: Option<f64>,
) -> Result<JsValue, JsError> {
    check_view_size(width, height)?;
    let fit = crate::label::fit_pose(&pairs_of(pairs)?, width, height, focal).map_err(js_error)?;
    to_js(&FitJs {
        r: fit.pose.rows(),
        t: fit.pose.t_array(),
        f: fit.focal_px,
        residuals: fit.residuals_px,
        rms: fit.rms_px,
    })
}

fn frame_of(photo: &Photo, image: &str) -> crate::label::PhotoFrame {
    crate::label::PhotoFrame {
        image: image.to_owned(),
        width: photo.photo.original_width,
        height: photo.photo.original_height,
        scale: photo.photo.scale,
    }
}

/// The ground-truth JSON of docs/METHOD.md for `model` in `photo` (file name `image`) at `pose`
/// (`{R, t, f}`, f in working pixels), with the pairs `[X, Y, Z, u, v, ...]` (working pixels) kept
/// under `"label"`; the file's pixels are the original photo's.
#[wasm_bindgen(js_name = exportLabel)]
pub fn export_label(
    model: &Model,
    photo: &Photo,
    image: &str,
    #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
    pairs: &[f64],
    focal_known: bool,
) -> Result<String, JsError> {
    let (w, h) = (photo.width(), photo.height());
    let cam = camera_of(pose, w, h)?;
    let pairs = pairs_of(pairs)?;
    crate::label::write_label(
        &model.mesh,
        &model.name,
        &frame_of(photo, image),
        (w, h),
        &cam.pose,
        cam.intrinsics.focal_px,
        &pairs,
        focal_known,
    )
    .map_err(js_error)
}

#[derive(Serialize)]
struct LabelJs {
    pose: PoseJs,
    pairs: Vec<f64>,
    #[serde(rename = "focalKnown")]
    focal_known: bool,
}

/// Reads a ground-truth file `text` (named `file_name`) for `model` in `photo`, with or without
/// clicked pairs: `{pose: {R, t, f, width, height}, pairs: [X, Y, Z, u, v, ...], focalKnown}` in
/// working pixels.
#[wasm_bindgen(js_name = importLabel, unchecked_return_type = "ImportedLabel")]
pub fn import_label(
    model: &Model,
    photo: &Photo,
    text: &str,
    file_name: &str,
) -> Result<JsValue, JsError> {
    let frame = frame_of(photo, file_name);
    let label = crate::label::read_label(text.as_bytes(), file_name, &model.name, &frame)
        .map_err(js_error)?;
    let o = label
        .truth
        .objects
        .first()
        .ok_or_else(|| JsError::new("the file holds no object"))?;
    let pose = PoseJs {
        r: o.pose.rows(),
        t: o.pose.t_array(),
        f: o.focal_px * frame.scale,
        width: photo.width(),
        height: photo.height(),
    };
    let pairs = label
        .pairs
        .iter()
        .flat_map(|p| {
            [
                p.model_xyz.x,
                p.model_xyz.y,
                p.model_xyz.z,
                p.pixel.x,
                p.pixel.y,
            ]
        })
        .collect();
    to_js(&LabelJs {
        pose,
        pairs,
        focal_known: label.focal_known,
    })
}
