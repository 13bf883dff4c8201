//! Evaluation: the Eq. 9 pose error, pose and box AP, and the ground-truth / detections contracts.
//!
//! - [`contract`]: the JSON files of docs/METHOD.md (the one place they are read and written).
//! - [`metric`]: Eq. 9 (the geometry's, [`crate::geometry::pose_error`]).
//! - [`symmetry`]: rotational symmetry about the vertical axis and the symmetry-aware Eq. 9.
//! - [`ap`]: PASCAL-VOC average precision.
//! - [`reliability`]: per-detection errors and how well `confidence` predicts them.
//! - [`evaluate`] (here): all figures of `finepose eval`, per model and averaged over models.
//! - `dataset` (native only): reading a ground-truth folder and a detections folder.
//!
//! Figures per model m (over the images whose ground truth holds m):
//! - `AP_pose@τ` (τ = 0.05, 0.1, 0.2): VOC AP with "correct" = Eq. 9 error < τ; `AP_pose_sym@τ`
//!   (τ = 0.05, 0.1) the same with the symmetric error (only with [`EvalOptions::symmetric`],
//!   otherwise `null`).
//! - `AP_bbox@0.5`, `AP_bbox@0.8`: VOC AP with "correct" = IoU with the visible box ≥ threshold.
//! - `median_err`: per image holding m, the error of m's best-scored detection in that image to
//!   the nearest object of m there (∞ when the image has no detection of m: a miss must not make
//!   the median look better); the median of those (mean of the two middle values for an even
//!   count); written as `null` when infinite. `top1@0.1`: the fraction of those errors below 0.1.
//!   Both use the symmetric error when [`EvalOptions::symmetric`] is set.
//! - `mean`: for every key, the plain mean over the models in the ground truth (`null` if any
//!   model's value is `null`).

pub mod ap;
pub mod contract;
#[cfg(not(target_arch = "wasm32"))]
pub mod dataset;
pub mod metric;
pub mod reliability;
pub mod scenes;
pub mod symmetry;

pub use contract::{
    BBox, Detection, Detections, EvalError, GroundTruth, GtObject, read_detections,
    read_ground_truth, write_detections, write_ground_truth,
};
pub use metric::pose_error;
pub use symmetry::{
    SymmetryKind, VerticalSymmetry, detect_symmetry, read_symmetry_sidecar, symmetric_pose_error,
};

use crate::geometry::{Point3, Real};
use crate::model::mesh::Mesh;
use ap::{Criterion, Ranked, average_precision};
use std::collections::BTreeMap;

/// Pose-error thresholds of `AP_pose@τ`.
pub const POSE_THRESHOLDS: [Real; 3] = [0.05, 0.1, 0.2];
/// Pose-error thresholds of `AP_pose_sym@τ`.
pub const SYM_THRESHOLDS: [Real; 2] = [0.05, 0.1];
/// IoU thresholds of `AP_bbox@τ`.
pub const IOU_THRESHOLDS: [Real; 2] = [0.5, 0.8];
/// The threshold of `top1@0.1`.
pub const TOP1_THRESHOLD: Real = 0.1;

/// One evaluated image: its ground truth and the detections made on it (empty when none).
#[derive(Debug, Clone, PartialEq)]
pub struct EvalImage {
    /// The ground truth.
    pub truth: GroundTruth,
    /// The detections.
    pub detections: Detections,
}

/// What the evaluator needs of a model: its vertices (Eq. 9) and its symmetry.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalModel {
    /// Vertex positions, model frame (after node transforms).
    pub vertices: Vec<Point3>,
    /// The symmetry about the vertical axis.
    pub symmetry: VerticalSymmetry,
}

impl EvalModel {
    /// From a mesh: its vertices, and the declared symmetry kind (about the box centre) or, when
    /// `declared` is `None`, the one [`detect_symmetry`] finds.
    pub fn from_mesh(mesh: &Mesh, declared: Option<SymmetryKind>) -> Self {
        let symmetry = match declared {
            Some(kind) => VerticalSymmetry::about_centre_of(mesh, kind),
            None => detect_symmetry(mesh),
        };
        Self {
            vertices: mesh.positions().to_vec(),
            symmetry,
        }
    }
}

/// Options of [`evaluate`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EvalOptions {
    /// Also compute the symmetric figures, and use the symmetric error for `median_err` and
    /// `top1@0.1`. Default: false.
    pub symmetric: bool,
}

/// The figures of one model (or their means).
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// `AP_pose@0.05`, `@0.1`, `@0.2`.
    pub ap_pose: [Real; 3],
    /// `AP_pose_sym@0.05`, `@0.1` (`None` without the symmetric option).
    pub ap_pose_sym: Option<[Real; 2]>,
    /// `AP_bbox@0.5`, `@0.8`.
    pub ap_bbox: [Real; 2],
    /// Median top-1 error (may be ∞).
    pub median_err: Real,
    /// Fraction of top-1 errors below 0.1.
    pub top1: Real,
}

/// Everything `finepose eval` reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Per model, by model name.
    pub per_model: BTreeMap<String, Figures>,
    /// Means over models.
    pub mean: Figures,
    /// Per model: ground-truth objects, detections, symmetry used.
    pub counts: BTreeMap<String, (usize, usize, SymmetryKind)>,
    /// Detections of models that appear in no ground truth (they count in no AP).
    pub unknown_model_detections: usize,
}

/// All figures of the module docs for `images`. `models` must hold every model named in the
/// ground truth.
pub fn evaluate(
    images: &[EvalImage],
    models: &BTreeMap<String, EvalModel>,
    options: EvalOptions,
) -> Result<Report, EvalError> {
    let mut names: Vec<&str> = images
        .iter()
        .flat_map(|im| im.truth.objects.iter().map(|o| o.model.as_str()))
        .collect();
    names.sort_unstable();
    names.dedup();
    let mut per_model = BTreeMap::new();
    let mut counts = BTreeMap::new();
    for name in &names {
        let model = models
            .get(*name)
            .ok_or_else(|| EvalError::MissingModel((*name).to_owned()))?;
        let (figures, objects, dets) = evaluate_model(images, name, model, options);
        per_model.insert((*name).to_owned(), figures);
        counts.insert((*name).to_owned(), (objects, dets, model.symmetry.kind));
    }
    let unknown_model_detections = images
        .iter()
        .flat_map(|im| &im.detections.detections)
        .filter(|d| names.binary_search(&d.model.as_str()).is_err())
        .count();
    let mean = mean_figures(per_model.values(), options.symmetric);
    Ok(Report {
        per_model,
        mean,
        counts,
        unknown_model_detections,
    })
}

fn evaluate_model(
    images: &[EvalImage],
    name: &str,
    model: &EvalModel,
    options: EvalOptions,
) -> (Figures, usize, usize) {
    let v = &model.vertices;
    // Global object ids for this model.
    let mut first_id = Vec::with_capacity(images.len());
    let mut objects = 0;
    for im in images {
        first_id.push(objects);
        objects += im.truth.objects.iter().filter(|o| o.model == name).count();
    }
    let mut plain = Vec::new();
    let mut sym = Vec::new();
    let mut boxes = Vec::new();
    let mut top1 = Vec::new();
    for (i, im) in images.iter().enumerate() {
        let gts: Vec<(usize, &GtObject)> = im
            .truth
            .objects
            .iter()
            .filter(|o| o.model == name)
            .enumerate()
            .map(|(k, o)| (first_id[i] + k, o))
            .collect();
        let mut best_in_image: Option<(Real, Real)> = None; // (score, top-1 error)
        for (index, d) in im
            .detections
            .detections
            .iter()
            .enumerate()
            .filter(|(_, d)| d.model == name)
        {
            let e_plain: Vec<(usize, Real)> = gts
                .iter()
                .map(|&(id, g)| (id, pose_error(v, &d.pose, &g.pose)))
                .collect();
            let e_sym: Vec<(usize, Real)> = if options.symmetric {
                gts.iter()
                    .map(|&(id, g)| {
                        (
                            id,
                            symmetric_pose_error(v, &model.symmetry, &d.pose, &g.pose),
                        )
                    })
                    .collect()
            } else {
                vec![]
            };
            let ious: Vec<(usize, Real)> = gts
                .iter()
                .map(|&(id, g)| (id, d.bbox.iou(&g.bbox)))
                .collect();
            let err = if options.symmetric { &e_sym } else { &e_plain };
            let nearest = err.iter().map(|&(_, e)| e).fold(Real::INFINITY, Real::min);
            // Best score first; ties keep the earlier detection of the file.
            if best_in_image.is_none_or(|(s, _)| d.score > s) {
                best_in_image = Some((d.score, nearest));
            }
            let r = |candidates| Ranked {
                score: d.score,
                image: i,
                index,
                candidates,
            };
            plain.push(r(e_plain));
            sym.push(r(e_sym));
            boxes.push(r(ious));
        }
        if !gts.is_empty() {
            top1.push(best_in_image.map_or(Real::INFINITY, |(_, e)| e));
        }
    }
    let ap = |dets: &[Ranked], c| average_precision(dets, objects, c).unwrap_or(0.0);
    let figures = Figures {
        ap_pose: POSE_THRESHOLDS.map(|t| ap(&plain, Criterion::ErrorBelow(t))),
        ap_pose_sym: options
            .symmetric
            .then(|| SYM_THRESHOLDS.map(|t| ap(&sym, Criterion::ErrorBelow(t)))),
        ap_bbox: IOU_THRESHOLDS.map(|t| ap(&boxes, Criterion::IouAtLeast(t))),
        median_err: median(&mut top1),
        top1: if top1.is_empty() {
            0.0
        } else {
            top1.iter().filter(|&&e| e < TOP1_THRESHOLD).count() as Real / top1.len() as Real
        },
    };
    (figures, objects, plain.len())
}

/// The median (mean of the two middle values for an even count; ∞ stays ∞); ∞ when empty.
pub fn median(values: &mut [Real]) -> Real {
    if values.is_empty() {
        return Real::INFINITY;
    }
    values.sort_by(|a, b| a.total_cmp(b));
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) * 0.5
    }
}

fn mean_figures<'a>(all: impl Iterator<Item = &'a Figures> + Clone, symmetric: bool) -> Figures {
    let n = all.clone().count().max(1) as Real;
    let m = |f: &dyn Fn(&Figures) -> Real| all.clone().map(f).sum::<Real>() / n;
    Figures {
        ap_pose: [0, 1, 2].map(|i| m(&|f| f.ap_pose[i])),
        ap_pose_sym: symmetric.then(|| [0, 1].map(|i| m(&|f| f.ap_pose_sym.map_or(0.0, |s| s[i])))),
        ap_bbox: [0, 1].map(|i| m(&|f| f.ap_bbox[i])),
        median_err: m(&|f| f.median_err),
        top1: m(&|f| f.top1),
    }
}

fn number(x: Real) -> serde_json::Value {
    serde_json::Number::from_f64(x).map_or(serde_json::Value::Null, serde_json::Value::Number)
}

impl Figures {
    /// The figures under docs/METHOD.md's keys (`AP_pose@0.1`, ...); non-finite values are `null`.
    pub fn to_json(&self) -> serde_json::Value {
        let mut o = serde_json::Map::new();
        for (t, v) in POSE_THRESHOLDS.iter().zip(self.ap_pose) {
            o.insert(format!("AP_pose@{t}"), number(v));
        }
        for (i, t) in SYM_THRESHOLDS.iter().enumerate() {
            o.insert(
                format!("AP_pose_sym@{t}"),
                self.ap_pose_sym
                    .map_or(serde_json::Value::Null, |s| number(s[i])),
            );
        }
        for (t, v) in IOU_THRESHOLDS.iter().zip(self.ap_bbox) {
            o.insert(format!("AP_bbox@{t}"), number(v));
        }
        o.insert("median_err".into(), number(self.median_err));
        o.insert(format!("top1@{TOP1_THRESHOLD}"), number(self.top1));
        serde_json::Value::Object(o)
    }
}

impl Report {
    /// `{"mean": {...}, "per_model": {"lack.glb": {...}}, "symmetry": {"lack.glb": "4-fold"}}`.
    pub fn to_json(&self) -> serde_json::Value {
        let per_model: serde_json::Map<String, serde_json::Value> = self
            .per_model
            .iter()
            .map(|(k, f)| (k.clone(), f.to_json()))
            .collect();
        let symmetry: serde_json::Map<String, serde_json::Value> = self
            .counts
            .iter()
            .map(|(k, c)| (k.clone(), serde_json::Value::String(c.2.to_string())))
            .collect();
        serde_json::json!({"mean": self.mean.to_json(), "per_model": per_model, "symmetry": symmetry})
    }

    /// A readable table: one row per model and a mean row.
    pub fn table(&self) -> String {
        let fmt = |x: Real| {
            if x.is_finite() {
                format!("{x:.4}")
            } else {
                "inf".to_owned()
            }
        };
        let sym = |f: &Figures, i: usize| f.ap_pose_sym.map_or("-".to_owned(), |s| fmt(s[i]));
        let mut out = format!(
            "{:<24} {:>5} {:>5} {:>11} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>8} {:>7}\n",
            "model",
            "objs",
            "dets",
            "symmetry",
            "P@0.05",
            "P@0.1",
            "P@0.2",
            "S@0.05",
            "S@0.1",
            "B@0.5",
            "B@0.8",
            "med_err",
            "top1"
        );
        let row = |name: &str, objs: String, dets: String, s: String, f: &Figures| {
            format!(
                "{:<24} {:>5} {:>5} {:>11} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>8} {:>7}\n",
                name,
                objs,
                dets,
                s,
                fmt(f.ap_pose[0]),
                fmt(f.ap_pose[1]),
                fmt(f.ap_pose[2]),
                sym(f, 0),
                sym(f, 1),
                fmt(f.ap_bbox[0]),
                fmt(f.ap_bbox[1]),
                fmt(f.median_err),
                fmt(f.top1)
            )
        };
        for (name, f) in &self.per_model {
            let (o, d, s) = self
                .counts
                .get(name)
                .copied()
                .unwrap_or((0, 0, SymmetryKind::None));
            out += &row(name, o.to_string(), d.to_string(), s.to_string(), f);
        }
        out += &row(
            "mean over models",
            String::new(),
            String::new(),
            String::new(),
            &self.mean,
        );
        out += "P = pose AP (Eq. 9 below the threshold), S = the same with symmetry, B = box AP at IoU; med_err and top1@0.1 use the top detection per image.\n";
        if self.unknown_model_detections > 0 {
            out += &format!(
                "{} detections name models that are in no ground truth; they count in no AP.\n",
                self.unknown_model_detections
            );
        }
        out
    }
}
