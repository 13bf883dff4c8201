//! The WebAssembly facade: the only `#[wasm_bindgen]` code of the crate. Each export is a thin shell
//! around a pure helper of the core; large data (meshes, photos, render buffers) stays in wasm memory
//! behind opaque handles; errors become JS exceptions carrying the error's sentence.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use crate::image::decode::{DecodeLimits, Photo as CorePhoto, decode_image, rgba_to_photo};
use crate::model::edges::MeshEdges;
use crate::model::gltf::load_model;
use crate::model::mesh::Mesh;
use crate::preview::{PreviewView, outline_flat, preview_camera};
use crate::render::Renderer;
use serde::Serialize;
use wasm_bindgen::prelude::*;

/// The shapes the exports take and return as plain objects, for pkg/finepose.d.ts (the exports name
/// them with `unchecked_param_type` / `unchecked_return_type`).
#[wasm_bindgen(typescript_custom_section)]
const TS_SHAPES: &str = r#"
/** A 3 × 3 matrix, row by row. */
export type Matrix3 = [[number, number, number], [number, number, number], [number, number, number]];
/** A 3-vector. */
export type Vec3 = [number, number, number];

/** A pose: model-to-camera rotation `R` (rows) and translation `t` (metres), focal length `f` in pixels. */
export interface Pose {
  R: Matrix3;
  t: Vec3;
  f: number;
}

/** A pose with the image size it is meant for. */
export interface SizedPose extends Pose {
  width: number;
  height: number;
}

/** What the demo page's sliders say (`poseFromOrbit`): degrees, metres, pixels of `width × height`. */
export interface OrbitView {
  azimuth: number;
  elevation: number;
  roll: number;
  distance: number;
  focal: number;
  width: number;
  height: number;
  x: number;
  y: number;
}

/** `Model.info()`: sizes in model units (metres). */
export interface ModelInfo {
  name: string;
  triangles: number;
  vertices: number;
  parts: number;
  size: Vec3;
  min: Vec3;
  max: Vec3;
  notes: string[];
}

/** The options of `new Detector(model, photo, options)`; an unknown field throws, naming it. */
export interface DetectorOptions {
  /** The focal length in the photo's original pixels; absent: from Exif with `useExif`, else estimated. */
  focal?: number;
  /** The random seed (default 1). */
  seed?: number;
  /** How many detections to report (default 5). */
  top?: number;
  /** A starting pose (working pixels), e.g. `fitPose`'s. */
  initial?: Pose;
  /** Without `focal`, use the focal length the photo's Exif states, when it states one (default false). */
  useExif?: boolean;
}

/** A stage of the pipeline, in order. */
export type Stage = "image" | "model" | "detectors" | "correspondences" | "candidates" | "scoring" | "refinement" | "done";

/** `Detector.step()`: where the session is. */
export interface Progress {
  /** The stage the last unit of work belonged to. */
  stage: Stage;
  /** Units done in that stage. */
  done: number;
  /** Units in that stage (may grow). */
  total: number;
  /** Whether the whole session has finished. */
  finished: boolean;
}

/** Where the focal length came from. */
export type FocalSource = "given" | "exif" | "estimated";

/** One detection, in the photo's original pixels. */
export interface Detection {
  /** The model's name (as given to `Model.fromBytes`). */
  model: string;
  /** The verification score. */
  score: number;
  /** The calibrated probability that the detection is right, in [0, 1]. */
  confidence?: number;
  /** Model-to-camera rotation (rows). */
  R: Matrix3;
  /** Model-to-camera translation, metres. */
  t: Vec3;
  /** Focal length, original pixels. */
  f: number;
  /** `[x0, y0, x1, y1]`, original pixels. */
  bbox: [number, number, number, number];
}

/** `JSON.parse(detector.result())`: the native CLI's detections JSON. */
export interface Detections {
  /** Best first. */
  detections: Detection[];
  /** Milliseconds per stage. */
  timings_ms: Record<string, number>;
  focal_source: FocalSource;
  /** Present (true) when the run was stopped early: the best verified so far (`Detector.stop()`). */
  stopped?: boolean;
}

/** `Detector.standIn()`: the simplified mesh the pipeline renders in place of a heavy model. */
export interface StandIn {
  /** The model's triangles. */
  modelTriangles: number;
  /** The stand-in's. */
  triangles: number;
  /** The simplification bound, a fraction of the model's largest extent. */
  errorRel: number;
  /** Whether the simplifier's regularisation made it. */
  regularized: boolean;
  /** The lowest silhouette IoU with the model over the check's views. */
  worstIou: number;
  /** The share of edge pixels within 1 px of the other mesh's (the lower of the two ways). */
  edgeShare: number;
}

/** `Detector.scoreTerms(n)`: `terms[i] = weights[i] · features[i]`, summing to `score`. */
export interface ScoreTerms {
  names: string[];
  weights: number[];
  detections: { rank: number; score: number; features: number[]; terms: number[] }[];
}

/** `Detector.templateInfo(point)`. */
export interface TemplateInfo {
  template: number;
  cluster: number;
  cells: number;
  selfScore: number;
  hits: number;
}

/** `Labeller.pick()`: the model point under a pixel. */
export interface Picked {
  point: Vec3;
  snap: "interest" | "vertex" | "surface";
}

/** `fitPose()`: the pose from clicked pairs, residuals per pair in pixels. */
export interface PoseFit extends Pose {
  residuals: number[];
  rms: number;
}

/** `importLabel()`: a ground-truth file read back (working pixels). */
export interface ImportedLabel {
  pose: SizedPose;
  pairs: number[];
  focalKnown: boolean;
}
"#;

/// Installs the panic hook once, so that a panic (there should be none) reaches the console with its
/// message instead of "unreachable".
#[wasm_bindgen(start)]
pub fn start() {
    console_error_panic_hook::set_once();
}

/// The crate version.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_owned()
}

/// The confidence from which a detection is called found
/// ([`crate::score::confidence::FOUND_CONFIDENCE`]).
#[wasm_bindgen(js_name = foundConfidence)]
pub fn found_confidence() -> f64 {
    crate::score::confidence::FOUND_CONFIDENCE
}

/// The detections of several models on one photo merged as `finepose detect` with several
/// `--model` merges them ([`crate::detection::Detections::merge_models`]): `results` are the
/// models' `Detector.result()` JSON in run order, `models` the names of every model of the run
/// (fewer results than models: the rest were skipped, and the merge is `stopped`). One object
/// region is explained by one model: a detection whose box overlaps a better-scored detection of
/// another model by more than [`crate::detection::CROSS_MODEL_MAX_IOU`] (IoU 0.5) is dropped. Returns
/// the merged detections JSON (`Detections`); throws on a result that is not detections JSON or on
/// more results than models.
#[wasm_bindgen(js_name = mergeDetections)]
pub fn merge_detections(results: Vec<String>, models: Vec<String>) -> Result<String, JsError> {
    if results.len() > models.len() {
        return Err(JsError::new(&format!(
            "mergeDetections: {} results for {} models",
            results.len(),
            models.len()
        )));
    }
    let parts = results
        .iter()
        .zip(&models)
        .map(|(json, name)| {
            let file = format!("the detections of {name}");
            let mut d =
                crate::eval::contract::read_detections(json.as_bytes(), &file).map_err(js_error)?;
            // The reader re-orthonormalises R (for the maths downstream); the merge passes every
            // detection on unchanged, number for number as the model's Detector and the CLI wrote it.
            let exact: ExactRotations = serde_json::from_str(json).map_err(js_error)?;
            for (det, r) in d.detections.iter_mut().zip(exact.detections) {
                det.pose.rotation = crate::geometry::Matrix3::from_fn(|i, j| r.r[i][j]);
            }
            Ok((name.clone(), d))
        })
        .collect::<Result<Vec<_>, JsError>>()?;
    let merged = crate::detection::Detections::merge_models(parts, models.len());
    crate::eval::contract::write_detections(&merged).map_err(js_error)
}

/// The rotations of a detections JSON as written (see [`merge_detections`]).
#[derive(serde::Deserialize)]
struct ExactRotations {
    detections: Vec<ExactRotation>,
}

#[derive(serde::Deserialize)]
struct ExactRotation {
    #[serde(rename = "R")]
    r: [[f64; 3]; 3],
}

fn js_error(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

fn to_js<T: Serialize>(value: &T) -> Result<JsValue, JsError> {
    value
        .serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(js_error)
}

/// A loaded, validated model and its edge analysis.
#[wasm_bindgen]
pub struct Model {
    name: String,
    mesh: Mesh,
    edges: MeshEdges,
    notes: Vec<String>,
}

#[derive(Serialize)]
struct ModelInfo<'a> {
    name: &'a str,
    triangles: usize,
    vertices: usize,
    parts: usize,
    size: [f64; 3],
    min: [f64; 3],
    max: [f64; 3],
    notes: &'a [String],
}

#[wasm_bindgen]
impl Model {
    /// Loads a .glb or a .gltf with embedded (data: URI) buffers. External buffers cannot be read in
    /// a browser and give an error saying so.
    #[wasm_bindgen(js_name = fromBytes)]
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<Model, JsError> {
        let loaded = load_model(bytes, &|_| None).map_err(js_error)?;
        let edges = MeshEdges::new(&loaded.mesh);
        Ok(Model {
            name: name.to_owned(),
            mesh: loaded.mesh,
            edges,
            notes: loaded.notes,
        })
    }

    /// `{name, triangles, vertices, parts, size, min, max, notes}`; sizes in model units (metres).
    #[wasm_bindgen(unchecked_return_type = "ModelInfo")]
    pub fn info(&self) -> Result<JsValue, JsError> {
        let b = self.mesh.bounds();
        let s = b.size();
        to_js(&ModelInfo {
            name: &self.name,
            triangles: self.mesh.triangles().len(),
            vertices: self.mesh.positions().len(),
            parts: self.mesh.part_names().len(),
            size: [s.x, s.y, s.z],
            min: [b.min.x, b.min.y, b.min.z],
            max: [b.max.x, b.max.y, b.max.z],
            notes: &self.notes,
        })
    }
}

/// A decoded photo at its working size (long side ≤ 1024 px by default).
#[wasm_bindgen]
pub struct Photo {
    photo: CorePhoto,
}

#[wasm_bindgen]
impl Photo {
    /// Decodes PNG or JPEG bytes, refusing oversized headers before decoding.
    pub fn decode(bytes: &[u8]) -> Result<Photo, JsError> {
        decode_image(bytes, &DecodeLimits::default())
            .map(|photo| Photo { photo })
            .map_err(js_error)
    }

    /// Wraps RGBA pixels (from a canvas).
    #[wasm_bindgen(js_name = fromRgba)]
    pub fn from_rgba(rgba: &[u8], width: u32, height: u32) -> Result<Photo, JsError> {
        rgba_to_photo(rgba, width, height, &DecodeLimits::default())
            .map(|photo| Photo { photo })
            .map_err(js_error)
    }

    /// Working width in pixels.
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        self.photo.rgb.width()
    }
    /// Working height in pixels.
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        self.photo.rgb.height()
    }
    /// Working pixels per original pixel (1 unless the photo was downscaled).
    #[wasm_bindgen(getter)]
    pub fn scale(&self) -> f64 {
        self.photo.scale
    }
    /// The original width.
    #[wasm_bindgen(getter, js_name = originalWidth)]
    pub fn original_width(&self) -> u32 {
        self.photo.original_width
    }
    /// The original height.
    #[wasm_bindgen(getter, js_name = originalHeight)]
    pub fn original_height(&self) -> u32 {
        self.photo.original_height
    }
    /// The focal length the photo's Exif states, in original pixels (undefined when none).
    #[wasm_bindgen(getter, js_name = exifFocal)]
    pub fn exif_focal(&self) -> Option<f64> {
        self.photo.exif_focal.map(|e| e.focal_px)
    }
    /// Where the Exif focal length came from, in words (undefined when none).
    #[wasm_bindgen(getter, js_name = exifFocalNote)]
    pub fn exif_focal_note(&self) -> Option<String> {
        self.photo.exif_focal.map(|e| e.describe())
    }
    /// The working pixels as RGBA (a copy, made once per photo for the canvas).
    pub fn rgba(&self) -> Vec<u8> {
        self.photo
            .rgb
            .pixels()
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect()
    }
}

#[derive(Serialize)]
struct PoseJs {
    #[serde(rename = "R")]
    r: [[f64; 3]; 3],
    t: [f64; 3],
    f: f64,
    width: u32,
    height: u32,
}

/// The pose the page's sliders describe: `view` is `{azimuth, elevation, roll, distance, focal,
/// width, height, x, y}`; returns `{R, t, f, width, height}` (the pose contract of the core).
#[wasm_bindgen(js_name = poseFromOrbit, unchecked_return_type = "SizedPose")]
pub fn pose_from_orbit(
    model: &Model,
    #[wasm_bindgen(unchecked_param_type = "OrbitView")] view: JsValue,
) -> Result<JsValue, JsError> {
    let v: PreviewView = serde_wasm_bindgen::from_value(view).map_err(js_error)?;
    check_view_size(v.width, v.height)?;
    let cam = preview_camera(&model.mesh, &v).map_err(js_error)?;
    to_js(&PoseJs {
        r: cam.pose.rows(),
        t: cam.pose.t_array(),
        f: cam.intrinsics.focal_px,
        width: v.width,
        height: v.height,
    })
}

#[derive(serde::Deserialize)]
struct PoseIn {
    #[serde(rename = "R")]
    r: [[f64; 3]; 3],
    t: [f64; 3],
    f: f64,
}

/// The largest image a facade call may render or describe, in pixels (width × height). A render keeps
/// 8 bytes per pixel (depth and face id), so this bounds one render at 128 MiB; the page works at the
/// photo's working size (long side ≤ 1024). Default: 4096 × 4096.
pub const MAX_VIEW_PIXELS: u64 = 4096 * 4096;

/// Refuses an image size the renderer would need gigabytes for (wasm would abort on the allocation
/// instead of returning an error).
fn check_view_size(width: u32, height: u32) -> Result<(), JsError> {
    let pixels = u64::from(width) * u64::from(height);
    if pixels > MAX_VIEW_PIXELS {
        return Err(JsError::new(&format!(
            "the image size {width} × {height} is too large to render here: at most {MAX_VIEW_PIXELS} pixels (4096 × 4096) are allowed"
        )));
    }
    Ok(())
}

fn camera_of(pose: JsValue, width: u32, height: u32) -> Result<crate::Camera, JsError> {
    check_view_size(width, height)?;
    let p: PoseIn = serde_wasm_bindgen::from_value(pose).map_err(js_error)?;
    let pose = crate::ModelToCamera::from_rows(p.r, p.t).map_err(js_error)?;
    let intrinsics = crate::Intrinsics::new(p.f, width, height).map_err(js_error)?;
    Ok(crate::Camera { intrinsics, pose })
}

/// Renders models; keeps its buffers between calls.
#[wasm_bindgen]
pub struct Viewer {
    renderer: Renderer,
}

#[wasm_bindgen]
impl Viewer {
    /// A viewer with empty buffers.
    #[wasm_bindgen(constructor)]
    #[allow(clippy::new_without_default)]
    pub fn new() -> Viewer {
        Viewer {
            renderer: Renderer::new(),
        }
    }

    /// The visible outline of `model` at `pose` (`{R, t, f}`) in an image `width × height`, as
    /// `[x0, y0, x1, y1, ...]` in pixels.
    pub fn outline(
        &mut self,
        model: &Model,
        #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
        width: u32,
        height: u32,
    ) -> Result<Vec<f32>, JsError> {
        let cam = camera_of(pose, width, height)?;
        Ok(outline_flat(
            &model.mesh,
            &model.edges,
            &mut self.renderer,
            &cam,
        ))
    }

    /// A hex fingerprint of the depth and face buffers of a render (to compare with native renders).
    pub fn fingerprint(
        &mut self,
        model: &Model,
        #[wasm_bindgen(unchecked_param_type = "Pose")] pose: JsValue,
        width: u32,
        height: u32,
    ) -> Result<String, JsError> {
        let cam = camera_of(pose, width, height)?;
        let render = self.renderer.render(&model.mesh, &cam);
        Ok(format!("{:016x}", crate::render::fingerprint(render)))
    }
}

/// The labelling tool (the paper's Fig. 4) for one model: the shaded model view and picking on it.
#[wasm_bindgen]
pub struct Labeller {
    renderer: Renderer,
    interest: Vec<crate::geometry::Point3>,
    shaded: bool,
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

/// `performance.now()` in milliseconds (browsers and Node), or `Date.now()` when absent.
fn now_ms() -> f64 {
    let perf = js_sys::Reflect::get(&js_sys::global(), &JsValue::from_str("performance")).ok();
    if let Some(perf) = perf.filter(|p| p.is_object()) {
        if let Ok(f) = js_sys::Reflect::get(&perf, &JsValue::from_str("now")) {
            if let Some(f) = f.dyn_ref::<js_sys::Function>() {
                if let Some(t) = f.call0(&perf).ok().and_then(|v| v.as_f64()) {
                    return t;
                }
            }
        }
    }
    js_sys::Date::now()
}

/// The options of `new Detector(model, photo, options)` (TypeScript: `DetectorOptions`). An unknown
/// field (a misspelt one, `focalPx`) throws, naming it.
#[derive(serde::Deserialize, Default)]
#[serde(default, deny_unknown_fields, rename_all = "camelCase")]
struct DetectorOptions {
    focal: Option<f64>,
    seed: Option<u64>,
    top: Option<usize>,
    /// A starting pose `{R, t, f}` (working pixels), e.g. the labelling tool's fit.
    initial: Option<PoseIn>,
    /// Without `focal`, take the focal length the photo's Exif states, when it states one (the
    /// native CLI's default); the result's `focal_source` is then `"exif"`.
    use_exif: Option<bool>,
}

/// Reads `new Detector`'s options, refusing unknown fields. serde-wasm-bindgen reads a struct by
/// looking up its known fields only, so `deny_unknown_fields` would never fire there: the object
/// goes through a JSON value (undefined fields become null, read as absent) and serde_json reads it.
fn detector_options(options: JsValue) -> Result<DetectorOptions, JsError> {
    if options.is_undefined() || options.is_null() {
        return Ok(DetectorOptions::default());
    }
    let value: serde_json::Value = serde_wasm_bindgen::from_value(options).map_err(js_error)?;
    serde_json::from_value(value)
        .map_err(|e| JsError::new(&format!("the Detector's options are not understood: {e}")))
}

/// The whole detection pipeline, run in slices (the page's worker, www/session-worker.js, or a slice per
/// animation frame on the main thread): `step(budgetMs)` does work until the budget is spent (at
/// least one indivisible unit) and returns `{stage, done, total, finished}`.
#[wasm_bindgen]
pub struct Detector {
    session: crate::session::Session,
    timings: std::collections::BTreeMap<String, f64>,
    /// The novel view of one reported detection (its rank and the render at its pose), kept while
    /// the slider turns it.
    novel: Option<(usize, crate::render::NovelView)>,
    /// The photo's Hough segments, once asked for (computed once).
    hough: Option<Vec<f32>>,
    /// Whether the focal length came from the photo's Exif (`useExif`): the result says `"exif"`.
    exif_focal: bool,
}

/// The scored candidate behind reported detection `rank` (0 = best).
fn reported_candidate(
    session: &crate::session::Session,
    rank: usize,
) -> Option<&crate::session::ScoredCandidate> {
    session.reported(rank)
}

/// The camera of reported detection `rank` at the photo's working size.
fn reported_camera(session: &crate::session::Session, rank: usize) -> Option<crate::Camera> {
    let c = reported_candidate(session, rank)?;
    let photo = session.photo();
    let intrinsics =
        crate::Intrinsics::new(c.proposal.focal_px, photo.rgb.width(), photo.rgb.height()).ok()?;
    Some(crate::Camera {
        intrinsics,
        pose: c.proposal.pose,
    })
}

#[derive(Serialize)]
struct ScoreTermsJs {
    /// `VERIFY_NAMES`, in order.
    names: Vec<&'static str>,
    /// The session's verification weights (`ScoreWeights::verify`), in order.
    weights: Vec<f64>,
    detections: Vec<DetectionTermsJs>,
}

#[derive(Serialize)]
struct DetectionTermsJs {
    rank: usize,
    /// The reported score (the sum of `terms`).
    score: f64,
    /// The verification features.
    features: Vec<f64>,
    /// weight × feature per term.
    terms: Vec<f64>,
}

/// The verification score of the first `n` reported detections broken down by term.
fn score_terms(session: &crate::session::Session, n: usize) -> ScoreTermsJs {
    use crate::session::VERIFY_NAMES;
    let weights = session.weights().verify;
    let count = session.result().map_or(0, |r| r.detections.len()).min(n);
    let detections = (0..count)
        .filter_map(|rank| {
            let c = reported_candidate(session, rank)?;
            let x = session.verification_features(c)?;
            let terms = x.iter().zip(&weights).map(|(a, w)| a * w).collect();
            Some(DetectionTermsJs {
                rank,
                score: c.coverage.unwrap_or(0.0),
                features: x.to_vec(),
                terms,
            })
        })
        .collect();
    ScoreTermsJs {
        names: VERIFY_NAMES.to_vec(),
        weights: weights.to_vec(),
        detections,
    }
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct StandInJs {
    model_triangles: usize,
    triangles: usize,
    error_rel: f64,
    regularized: bool,
    worst_iou: f64,
    edge_share: f64,
}

#[derive(Serialize)]
struct TemplateInfoJs {
    template: usize,
    cluster: usize,
    cells: u32,
    #[serde(rename = "selfScore")]
    self_score: f32,
    hits: usize,
}

/// Detections as `[x, y, point, score, ...]` (working pixels).
fn flat_hits(found: &[crate::detect::TemplateHit]) -> Vec<f32> {
    found
        .iter()
        .flat_map(|c| [c.pixel.x as f32, c.pixel.y as f32, c.point as f32, c.score])
        .collect()
}

impl Detector {
    /// The model rendered at the overview pose in an image `width × height`.
    fn overview_render(&self, width: u32, height: u32) -> Result<crate::render::Render, JsError> {
        check_view_size(width, height)?;
        let cam = crate::detect::views::overview_camera(self.session.mesh(), width, height)
            .map_err(js_error)?;
        Ok(crate::render::render(self.session.mesh(), &cam))
    }

    /// Point `point`'s template and its index, once the detectors are trained.
    fn point_template(&self, point: usize) -> Option<(usize, &crate::detect::Template)> {
        let bank = self.session.template_bank()?;
        let i = crate::detect::views::point_template(bank, self.session.correspondences(), point)?;
        Some((i, bank.templates.get(i)?))
    }
}

#[wasm_bindgen]
impl Detector {
    /// A detector for `model` in `photo`; `options` is `{focal?, seed?, top?, initial?, useExif?}`
    /// (`DetectorOptions`: focal in the photo's original pixels; absent = from Exif with `useExif`,
    /// else estimated). An unknown option throws, naming it.
    #[wasm_bindgen(constructor)]
    pub fn new(
        model: &Model,
        photo: &Photo,
        #[wasm_bindgen(unchecked_param_type = "DetectorOptions | undefined | null")]
        options: JsValue,
    ) -> Result<Detector, JsError> {
        let o = detector_options(options)?;
        let exif = if o.focal.is_none() && o.use_exif == Some(true) {
            photo.photo.exif_focal
        } else {
            None
        };
        let defaults = crate::session::SessionOptions::default();
        let options = crate::session::SessionOptions {
            model_name: model.name.clone(),
            focal_px: o.focal.or(exif.map(|e| e.focal_px)),
            seed: o.seed.unwrap_or(defaults.seed),
            report_top: o.top.unwrap_or(defaults.report_top),
            initial: match o.initial {
                Some(p) => Some((
                    crate::ModelToCamera::from_rows(p.r, p.t).map_err(js_error)?,
                    p.f,
                )),
                None => None,
            },
            ..defaults
        };
        let session =
            crate::session::Session::new(model.mesh.clone(), photo.photo.clone(), options)
                .map_err(js_error)?;
        Ok(Detector {
            session,
            timings: Default::default(),
            novel: None,
            hough: None,
            exif_focal: exif.is_some(),
        })
    }

    /// Works for about `budget_ms` milliseconds (at least one indivisible unit); returns
    /// `{stage, done, total, finished}`. The slice's time is counted to the stage it started in.
    #[wasm_bindgen(unchecked_return_type = "Progress")]
    pub fn step(&mut self, budget_ms: f64) -> Result<JsValue, JsError> {
        let start = now_ms();
        let stage = self.session.stage();
        let deadline = start + budget_ms.max(0.0);
        let mut clock = || now_ms() >= deadline;
        let p = self.session.step(&mut clock).map_err(js_error)?;
        // A step after the end does no work: it must not add a "done" timing to the result.
        if stage != crate::session::Stage::Done {
            *self.timings.entry(stage.name().to_owned()).or_default() += now_ms() - start;
        }
        to_js(&p)
    }

    /// Ends the run now and keeps what is verified ([`crate::session::Session::stop`]): the
    /// detections JSON of [`Self::result`] with `stopped: true` over the candidates verified so
    /// far; after the end, the result as it is; `undefined` (and the run can go on) while nothing
    /// is verified yet.
    pub fn stop(&mut self) -> Result<Option<String>, JsError> {
        if self.session.stop().is_none() {
            return Ok(None);
        }
        self.result()
    }

    /// The outline of the best verified detection so far (segments `[x0, y0, x1, y1, ...]`, working
    /// pixels), while the refinement runs and after; empty before anything is verified.
    #[wasm_bindgen(js_name = bestSoFarOutline)]
    pub fn best_so_far_outline(&self, model: &Model) -> Vec<f32> {
        let photo = self.session.photo();
        let (w, h) = (photo.rgb.width(), photo.rgb.height());
        let Some(c) = self.session.best_so_far() else {
            return Vec::new();
        };
        let Ok(intrinsics) = crate::Intrinsics::new(c.proposal.focal_px, w, h) else {
            return Vec::new();
        };
        outline_flat(
            &model.mesh,
            &model.edges,
            &mut Renderer::new(),
            &crate::Camera {
                intrinsics,
                pose: c.proposal.pose,
            },
        )
    }

    /// The detections JSON once finished (the native CLI's format, `Detections` in TypeScript, with
    /// `focal_source` `"given"`, `"exif"` or `"estimated"`), else `undefined`.
    pub fn result(&self) -> Result<Option<String>, JsError> {
        let Some(r) = self.session.result() else {
            return Ok(None);
        };
        let mut r = r.clone();
        r.timings_ms = self.timings.clone();
        if self.exif_focal {
            r.focal_source = Some("exif".to_owned());
        }
        crate::eval::contract::write_detections(&r)
            .map(Some)
            .map_err(js_error)
    }

    /// The simplified mesh the pipeline renders in place of a heavy model
    /// ([`crate::render::stand_in`]), once the model stage has run; `null` for a model rendered as
    /// it is (up to 2 000 triangles, or when no simplification looks like it).
    #[wasm_bindgen(js_name = standIn, unchecked_return_type = "StandIn | null")]
    pub fn stand_in(&self) -> Result<JsValue, JsError> {
        let Some((triangles, check)) = self.session.stand_in() else {
            return Ok(JsValue::NULL);
        };
        to_js(&StandInJs {
            model_triangles: self.session.mesh().triangles().len(),
            triangles,
            error_rel: check.error_rel,
            regularized: check.regularized,
            worst_iou: check.worst_iou,
            edge_share: check.edge_share,
        })
    }

    /// The verification score of the first `n` reported detections broken down by term, once
    /// finished: `{names, weights, detections: [{rank, score, features, terms}]}` with
    /// `terms[i] = weights[i] · features[i]` summing to `score` (the reported score).
    #[wasm_bindgen(js_name = scoreTerms, unchecked_return_type = "ScoreTerms")]
    pub fn score_terms(&self, n: usize) -> Result<JsValue, JsError> {
        to_js(&score_terms(&self.session, n))
    }

    /// The outline of reported detection `rank` (0 = best) as `[x0, y0, x1, y1, ...]` (working
    /// pixels); `null` before the result or for a rank not reported.
    #[wasm_bindgen(js_name = detectionOutline)]
    pub fn detection_outline(&self, model: &Model, rank: usize) -> Option<Vec<f32>> {
        let cam = reported_camera(&self.session, rank)?;
        Some(outline_flat(
            &model.mesh,
            &model.edges,
            &mut Renderer::new(),
            &cam,
        ))
    }

    /// The normal map of reported detection `rank` (0 = best) at its pose
    /// ([`crate::render::normals_rgba`]): RGBA bytes at the working size, transparent where the model
    /// is not; `null` before the result or for a rank not reported.
    #[wasm_bindgen(js_name = normalMap)]
    pub fn normal_map(&self, rank: usize) -> Option<Vec<u8>> {
        let cam = reported_camera(&self.session, rank)?;
        Some(crate::render::normals_rgba(
            &crate::render::render(self.session.mesh(), &cam),
            [0, 0, 0, 0],
        ))
    }

    /// Reported detection `rank` turned by `angle_deg` about the model's vertical axis, textured
    /// from the photo ([`crate::render::NovelView`]): RGBA bytes at the working size, transparent
    /// where the model is not; `null` before the result or for a rank not reported.
    #[wasm_bindgen(js_name = novelView)]
    pub fn novel_view(&mut self, rank: usize, angle_deg: f64) -> Option<Vec<u8>> {
        if self.novel.as_ref().is_none_or(|(r, _)| *r != rank) {
            let cam = reported_camera(&self.session, rank)?;
            self.novel = Some((
                rank,
                crate::render::NovelView::new(self.session.mesh(), &cam),
            ));
        }
        let (_, view) = self.novel.as_mut()?;
        Some(
            view.picture(
                self.session.mesh(),
                &self.session.photo().rgb,
                angle_deg,
                [0, 0, 0, 0],
            )
            .rgba,
        )
    }

    /// The photo's plain Canny map as 0/1 bytes (working size), once computed.
    #[wasm_bindgen(js_name = plainEdgeMap)]
    pub fn plain_edge_map(&self) -> Option<Vec<u8>> {
        self.session.plain_edge_map().map(|e| e.data.clone())
    }

    /// The edge map the pipeline reads (the photo's after surround inhibition: texture suppressed)
    /// as 0/1 bytes (working size), once computed.
    #[wasm_bindgen(js_name = inhibitedEdgeMap)]
    pub fn inhibited_edge_map(&self) -> Option<Vec<u8>> {
        self.session.inhibited_edge_map().map(|e| e.data.clone())
    }

    /// The orientation glyphs of the edge map's HOG (8-px cells, [`crate::image::views::hog_glyphs_rgba`])
    /// as RGBA bytes at the working size, once the pyramid is computed; else `null`.
    #[wasm_bindgen(js_name = hogGlyphs)]
    pub fn hog_glyphs(&self) -> Option<Vec<u8>> {
        let level = self.session.hog_pyramid()?.levels.first()?;
        let photo = self.session.photo();
        Some(crate::image::views::hog_glyphs_rgba(
            &level.map,
            photo.rgb.width(),
            photo.rgb.height(),
        ))
    }

    /// The distance transform of the edge map as a heat map ([`crate::image::views::distance_rgba`],
    /// pale at `cap_px` and beyond), RGBA bytes at the working size, once computed; else `null`.
    #[wasm_bindgen(js_name = distanceMap)]
    pub fn distance_map(&self, cap_px: f32) -> Option<Vec<u8>> {
        Some(crate::image::views::distance_rgba(
            &self.session.photo_features()?.distance,
            cap_px,
        ))
    }

    /// The superpixel boundaries in `[r, g, b, a]`, transparent elsewhere
    /// ([`crate::image::views::superpixel_boundaries_rgba`]), RGBA bytes at the working size, once
    /// computed; else `null`.
    #[wasm_bindgen(js_name = superpixelBoundaries)]
    pub fn superpixel_boundaries(&self, r: u8, g: u8, b: u8, a: u8) -> Option<Vec<u8>> {
        Some(crate::image::views::superpixel_boundaries_rgba(
            &self.session.photo_features()?.superpixels,
            [r, g, b, a],
        ))
    }

    /// The Hough lines of the edge map the pipeline reads (after surround inhibition) cut into their runs of edge pixels
    /// ([`crate::image::views::hough_segments`]) as `[x0, y0, x1, y1, ...]` (working pixels), once
    /// the edge map is computed; else `null`. Computed on the first call, then kept.
    #[wasm_bindgen(js_name = houghSegments)]
    pub fn hough_segments(&mut self) -> Result<Option<Vec<f32>>, JsError> {
        if self.hough.is_none() {
            let Some(edges) = self.session.inhibited_edge_map() else {
                return Ok(None);
            };
            self.hough = Some(crate::image::views::hough_segments(edges).map_err(js_error)?);
        }
        Ok(self.hough.clone())
    }

    /// The photo's LBP codes (uniform, P = 8, R = 1: the codes of the texture term) as a colour map
    /// ([`crate::image::views::lbp_rgba`]: red through green to violet by how many neighbours are
    /// at least as bright as the centre, grey where the pattern is not uniform), RGBA bytes at the
    /// working size, once computed; else `null`.
    #[wasm_bindgen(js_name = lbpMap)]
    pub fn lbp_map(&self) -> Option<Vec<u8>> {
        Some(crate::image::views::lbp_rgba(
            &self.session.photo_features()?.lbp,
        ))
    }

    /// The LDA detections as `[x, y, point, score, ...]` (working pixels).
    pub fn correspondences(&self) -> Vec<f32> {
        flat_hits(self.session.correspondences())
    }

    /// Each 3D point's best `k` detections over all its templates
    /// ([`crate::detect::views::hits_per_point`], the per-point ranking of Fig. 6) as
    /// `[x, y, point, score, ...]` (working pixels), point by point, best first; empty before the
    /// detectors are trained.
    #[wasm_bindgen(js_name = hitsPerPoint)]
    pub fn hits_per_point(&self, k: usize) -> Vec<f32> {
        let Some(bank) = self.session.template_bank() else {
            return Vec::new();
        };
        flat_hits(&crate::detect::views::hits_per_point(
            bank,
            self.session.correspondences(),
            k,
        ))
    }

    /// The number of 3D interest points (0 before the model stage).
    #[wasm_bindgen(js_name = pointCount)]
    pub fn point_count(&self) -> usize {
        self.session.interest_points().len()
    }

    /// The model shaded ([`crate::render::shaded_rgba`]) at the overview pose
    /// ([`crate::detect::views::overview_camera`]) in an image `width × height`, RGBA bytes on dark grey.
    #[wasm_bindgen(js_name = overviewShade)]
    pub fn overview_shade(&self, width: u32, height: u32) -> Result<Vec<u8>, JsError> {
        let render = self.overview_render(width, height)?;
        Ok(crate::render::shaded_rgba(&render, [34, 34, 34, 255]))
    }

    /// The 3D interest points at the overview pose of [`Detector::overview_shade`]:
    /// `[u, v, visible, ...]` (pixels, 1 when the model does not hide the point;
    /// [`crate::detect::views::points_in_view`]), point by point.
    #[wasm_bindgen(js_name = overviewPoints)]
    pub fn overview_points(&self, width: u32, height: u32) -> Result<Vec<f64>, JsError> {
        let render = self.overview_render(width, height)?;
        Ok(crate::detect::views::points_in_view(
            self.session.interest_points(),
            &render,
        ))
    }

    /// The template that stands for 3D point `point` ([`crate::detect::views::point_template`]:
    /// the one behind its best detection, else its best on its own patch) once the detectors are
    /// trained: `{template, cluster, cells, selfScore, hits}` (`hits`: the point's detections), or
    /// `null` when the point has no template.
    #[wasm_bindgen(js_name = templateInfo, unchecked_return_type = "TemplateInfo | null")]
    pub fn template_info(&self, point: usize) -> Result<JsValue, JsError> {
        let Some((i, t)) = self.point_template(point) else {
            return Ok(JsValue::NULL);
        };
        let hits = self
            .session
            .correspondences()
            .iter()
            .filter(|c| c.point == point)
            .count();
        to_js(&TemplateInfoJs {
            template: i,
            cluster: t.cluster,
            cells: t.cells,
            self_score: t.self_score,
            hits,
        })
    }

    /// The picture of point `point`'s template ([`crate::detect::views::template_picture_rgba`]:
    /// its training edge patch above the glyphs of its positive weights), RGBA bytes
    /// `cells·cell_px` wide and `2·cells·cell_px + 2` high (`cell_px` 1..=32), or `null` when the
    /// point has no template.
    #[wasm_bindgen(js_name = templatePicture)]
    pub fn template_picture(&self, point: usize, cell_px: u32) -> Option<Vec<u8>> {
        let (_, t) = self.point_template(point)?;
        Some(crate::detect::views::template_picture_rgba(t, cell_px.clamp(1, 32)).2)
    }

    /// Number of candidates found so far (RANSAC, then scored).
    #[wasm_bindgen(js_name = candidateCount)]
    pub fn candidate_count(&self) -> usize {
        self.session
            .candidates()
            .len()
            .max(self.session.scored().len())
    }

    /// Outlines of up to `n` candidates (the best first once scored), each as a flat segment
    /// array, concatenated with a leading count per candidate: `[k, x0, y0, x1, y1, ... (k×4), k, ...]`.
    #[wasm_bindgen(js_name = candidateOutlines)]
    pub fn candidate_outlines(&mut self, model: &Model, n: usize) -> Vec<f32> {
        let photo = self.session.photo();
        let (w, h) = (photo.rgb.width(), photo.rgb.height());
        let mut poses: Vec<(crate::ModelToCamera, f64)> = if self.session.scored().is_empty() {
            self.session
                .candidates()
                .iter()
                .map(|(p, f, _)| (*p, *f))
                .collect()
        } else {
            let mut s: Vec<_> = self.session.scored().iter().collect();
            s.sort_by(|a, b| b.score.total_cmp(&a.score));
            s.iter()
                .map(|c| (c.proposal.pose, c.proposal.focal_px))
                .collect()
        };
        poses.truncate(n);
        let mut out = Vec::new();
        let mut renderer = Renderer::new();
        for (pose, f) in poses {
            let Ok(intrinsics) = crate::Intrinsics::new(f, w, h) else {
                continue;
            };
            let seg = outline_flat(
                &model.mesh,
                &model.edges,
                &mut renderer,
                &crate::Camera { intrinsics, pose },
            );
            out.push((seg.len() / 4) as f32);
            out.extend(seg);
        }
        out
    }
}

// The benchmarks' exports (scripts/bench/), only with `--features bench`.
#[cfg(feature = "bench")]
mod bench;
// What a finished run answers for teaching (issue 29).
mod teach;
