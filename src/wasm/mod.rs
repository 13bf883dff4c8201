//! The WebAssembly facade: the only `#[wasm_bindgen]` code of the crate. Each export is a thin shell
//! around a pure helper of the core; large data (meshes, photos, render buffers) stays in wasm memory
//! behind opaque handles; errors become JS exceptions carrying the error's sentence.
//!
//! A file per facade: `inputs` (Model, Photo), `viewer` (the slider pose's outline), `label` (the
//! labelling tool), `detector` (the session and its views), `teach` (what a finished run answers
//! for teaching), `bench` (the benchmarks', with `--features bench`); this file the TypeScript
//! shapes, the module functions and the helpers they share.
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

// The inputs (Model, Photo), the slider pose's outline (Viewer), the labelling tool, the detector.
mod detector;
mod inputs;
mod label;
mod viewer;
pub use self::detector::Detector;
pub use self::inputs::{Model, Photo};
pub use self::label::*;
pub use self::viewer::Viewer;

// The benchmarks' exports (scripts/bench/), only with `--features bench`.
#[cfg(feature = "bench")]
mod bench;
// What a finished run answers for teaching (issue 29).
mod teach;
