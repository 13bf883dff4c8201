//! The ground-truth and detections JSON contracts of docs/METHOD.md, and the one place they are read and
//! written (the scene generator, the detector and the evaluator all go through here).
//!
//! Ground truth, one file per image:
//! `{"image": "0001.png", "width": 640, "height": 480, "objects": [{"model": "lack.glb",
//!   "R": [[..],[..],[..]], "t": [x, y, z], "f": 700.0, "bbox": [x0, y0, x1, y1], "visible_fraction": 1.0}]}`
//!
//! Detections, one file per image, named after it (`0001.png` → `0001.json`):
//! `{"detections": [{"model": "lack.glb", "score": 1.7, "R": [...], "t": [...], "f": 700.0,
//!   "bbox": [x0, y0, x1, y1]}], "timings_ms": {"stage": 12.5}}`
//!
//! R is row-major and `X_cam = R·X_model + t` (the pose contract of [`crate::geometry::camera`]);
//! bbox is in pixels on the image plane [0, W] × [0, H]. Readers validate once: every pose is a
//! rotation, every number finite and of sane size, every box ordered. Unknown keys are ignored, so
//! the files may grow; `timings_ms` may be absent (read as empty).
//!
//! The detection types are the pipeline's output ([`crate::detection`]), re-exported here with the
//! bound [`MAX_MAGNITUDE`]; the ground-truth types are the evaluator's own.

pub use crate::detection::{BBox, Detection, Detections, MAX_MAGNITUDE};
use crate::geometry::Real;
use crate::geometry::camera::ModelToCamera;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What went wrong in evaluation: reading files, validating them, or missing inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// A file is not valid JSON or does not have the contract's shape (missing key, wrong type).
    #[error("{file} is not a valid {what} file: {message}")]
    Parse {
        /// The file's name as the caller gave it.
        file: String,
        /// "ground truth", "detections" or "symmetry sidecar".
        what: &'static str,
        /// serde's description, with line and column.
        message: String,
    },
    /// An entry of a file has the right shape but an impossible value.
    #[error("{file}: {entry} {index} {message}")]
    Invalid {
        /// The file's name.
        file: String,
        /// "object" or "detection".
        entry: &'static str,
        /// Index of the entry in its list (0-based).
        index: usize,
        /// What is wrong, e.g. "has an R that is not a rotation matrix".
        message: String,
    },
    /// A value cannot be written: the writers refuse what the readers would refuse.
    #[error("the {what} cannot be written: {entry} {index} {message}")]
    Unwritable {
        /// "ground truth" or "detections".
        what: &'static str,
        /// "object", "detection", "timing" or "image".
        entry: &'static str,
        /// Index of the entry in its list (0-based).
        index: usize,
        /// What is wrong, e.g. "has score NaN, which must be a finite number".
        message: String,
    },
    /// A file could not be read.
    #[error("could not read {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The system's message.
        message: String,
    },
    /// No ground-truth files were found.
    #[error("no ground-truth files (*.json) were found in {0} or in its gt/ folder")]
    NoGroundTruth(String),
    /// The ground truth names a model that the evaluator was not given.
    #[error("the ground truth uses the model {0}, but its vertices were not provided")]
    MissingModel(String),
    /// A model could not be used (e.g. it could not be loaded).
    #[error("the model {model} could not be used: {message}")]
    Model {
        /// The model's name.
        model: String,
        /// Why.
        message: String,
    },
}

/// The ground truth of one image.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// The image's file name, e.g. `0001.png`.
    pub image: String,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The objects in the image.
    pub objects: Vec<GtObject>,
}

/// One ground-truth object.
#[derive(Debug, Clone, PartialEq)]
pub struct GtObject {
    /// The model's file name, e.g. `lack.glb`.
    pub model: String,
    /// The model-to-camera pose (JSON `R`, `t`).
    pub pose: ModelToCamera,
    /// Focal length in pixels (JSON `f`).
    pub focal_px: Real,
    /// The box of the object's visible pixels.
    pub bbox: BBox,
    /// Fraction of the object's projected area that is visible, in [0, 1].
    pub visible_fraction: Real,
}

#[derive(Serialize, Deserialize)]
struct RawGroundTruth {
    image: String,
    width: u32,
    height: u32,
    objects: Vec<RawGtObject>,
}

#[derive(Serialize, Deserialize)]
struct RawGtObject {
    model: String,
    #[serde(rename = "R")]
    r: [[Real; 3]; 3],
    t: [Real; 3],
    f: Real,
    bbox: [Real; 4],
    visible_fraction: Real,
}

#[derive(Serialize, Deserialize)]
struct RawDetections {
    detections: Vec<RawDetection>,
    #[serde(default)]
    timings_ms: BTreeMap<String, Real>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    focal_source: Option<String>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    stopped: bool,
}

#[derive(Serialize, Deserialize)]
struct RawDetection {
    model: String,
    score: Real,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    confidence: Option<Real>,
    #[serde(rename = "R")]
    r: [[Real; 3]; 3],
    t: [Real; 3],
    f: Real,
    bbox: [Real; 4],
}

/// Checks a detection's confidence (absent, or a probability); the message completes "detection 3 ...".
fn check_confidence(c: Option<Real>) -> Result<(), String> {
    match c {
        Some(c) if !(0.0..=1.0).contains(&c) => Err(format!(
            "has confidence {c}, which must be a probability between 0 and 1"
        )),
        _ => Ok(()),
    }
}

/// Checks the parts shared by objects and detections; the message completes "object 3 ...".
fn check_pose(
    r: [[Real; 3]; 3],
    t: [Real; 3],
    f: Real,
    bbox: [Real; 4],
) -> Result<(ModelToCamera, BBox), String> {
    if !r.iter().flatten().chain(&t).all(|v| v.is_finite()) {
        return Err("has a NaN or infinite number in R or t".into());
    }
    if let Some(v) = t.iter().find(|v| v.abs() > MAX_MAGNITUDE) {
        return Err(format!(
            "has a translation component of {v} m, beyond the limit of {MAX_MAGNITUDE} m"
        ));
    }
    let pose = ModelToCamera::from_rows(r, t).map_err(|_| {
        "has an R that is not a rotation matrix (orthonormal rows, determinant +1)".to_owned()
    })?;
    if !(f.is_finite() && f > 0.0 && f <= MAX_MAGNITUDE) {
        return Err(format!(
            "has a focal length f = {f}, which must be a positive number of pixels up to {MAX_MAGNITUDE}"
        ));
    }
    let bbox = BBox::from_array(bbox)
        .ok_or_else(|| format!("has a bbox {bbox:?} that is not [x0, y0, x1, y1] with x0 ≤ x1, y0 ≤ y1 and finite coordinates"))?;
    Ok((pose, bbox))
}

/// Parses a ground-truth file. `file_name` only labels errors.
pub fn read_ground_truth(bytes: &[u8], file_name: &str) -> Result<GroundTruth, EvalError> {
    let raw: RawGroundTruth = serde_json::from_slice(bytes).map_err(|e| EvalError::Parse {
        file: file_name.to_owned(),
        what: "ground truth",
        message: e.to_string(),
    })?;
    if raw.width == 0 || raw.height == 0 {
        return Err(EvalError::Parse {
            file: file_name.to_owned(),
            what: "ground truth",
            message: format!(
                "the image size {} × {} has a zero side",
                raw.width, raw.height
            ),
        });
    }
    let invalid = |index, message| EvalError::Invalid {
        file: file_name.to_owned(),
        entry: "object",
        index,
        message,
    };
    let mut objects = Vec::with_capacity(raw.objects.len());
    for (i, o) in raw.objects.into_iter().enumerate() {
        let (pose, bbox) = check_pose(o.r, o.t, o.f, o.bbox).map_err(|m| invalid(i, m))?;
        if !(0.0..=1.0).contains(&o.visible_fraction) {
            return Err(invalid(
                i,
                format!(
                    "has visible_fraction {}, which must be between 0 and 1",
                    o.visible_fraction
                ),
            ));
        }
        objects.push(GtObject {
            model: o.model,
            pose,
            focal_px: o.f,
            bbox,
            visible_fraction: o.visible_fraction,
        });
    }
    Ok(GroundTruth {
        image: raw.image,
        width: raw.width,
        height: raw.height,
        objects,
    })
}

/// Parses a detections file. `file_name` only labels errors.
pub fn read_detections(bytes: &[u8], file_name: &str) -> Result<Detections, EvalError> {
    let raw: RawDetections = serde_json::from_slice(bytes).map_err(|e| EvalError::Parse {
        file: file_name.to_owned(),
        what: "detections",
        message: e.to_string(),
    })?;
    let invalid = |index, message| EvalError::Invalid {
        file: file_name.to_owned(),
        entry: "detection",
        index,
        message,
    };
    let mut detections = Vec::with_capacity(raw.detections.len());
    for (i, d) in raw.detections.into_iter().enumerate() {
        if !d.score.is_finite() {
            return Err(invalid(
                i,
                format!("has score {}, which must be a finite number", d.score),
            ));
        }
        check_confidence(d.confidence).map_err(|m| invalid(i, m))?;
        let (pose, bbox) = check_pose(d.r, d.t, d.f, d.bbox).map_err(|m| invalid(i, m))?;
        detections.push(Detection {
            model: d.model,
            score: d.score,
            pose,
            focal_px: d.f,
            bbox,
            confidence: d.confidence,
        });
    }
    Ok(Detections {
        detections,
        timings_ms: raw.timings_ms,
        focal_source: raw.focal_source,
        stopped: raw.stopped,
    })
}

/// The ground-truth JSON of docs/METHOD.md (pretty-printed, keys as the contract spells them).
///
/// Every value is checked first, as [`read_ground_truth`] checks it (R a rotation, numbers finite
/// and of sane size, boxes ordered, `visible_fraction` in [0, 1]), so a NaN never reaches a file
/// (serde_json would write it as `null`) and whatever is written reads back.
pub fn write_ground_truth(gt: &GroundTruth) -> Result<String, EvalError> {
    let unwritable = |index, message| EvalError::Unwritable {
        what: "ground truth",
        entry: "object",
        index,
        message,
    };
    if gt.width == 0 || gt.height == 0 {
        return Err(EvalError::Unwritable {
            what: "ground truth",
            entry: "image",
            index: 0,
            message: format!(
                "has the size {} × {}, with a zero side",
                gt.width, gt.height
            ),
        });
    }
    let mut objects = Vec::with_capacity(gt.objects.len());
    for (i, o) in gt.objects.iter().enumerate() {
        let (r, t, f, bbox) = (
            o.pose.rows(),
            o.pose.t_array(),
            o.focal_px,
            o.bbox.to_array(),
        );
        check_pose(r, t, f, bbox).map_err(|m| unwritable(i, m))?;
        if !(0.0..=1.0).contains(&o.visible_fraction) {
            return Err(unwritable(
                i,
                format!(
                    "has visible_fraction {}, which must be between 0 and 1",
                    o.visible_fraction
                ),
            ));
        }
        objects.push(RawGtObject {
            model: o.model.clone(),
            r,
            t,
            f,
            bbox,
            visible_fraction: o.visible_fraction,
        });
    }
    let raw = RawGroundTruth {
        image: gt.image.clone(),
        width: gt.width,
        height: gt.height,
        objects,
    };
    serde_json::to_string_pretty(&raw).map_err(|e| unwritable(0, e.to_string()))
}

/// The detections JSON of docs/METHOD.md (pretty-printed).
///
/// Every value is checked first, as [`read_detections`] checks it, and every timing must be finite:
/// a NaN score, pose or timing is an error here instead of a `null` in the file.
pub fn write_detections(det: &Detections) -> Result<String, EvalError> {
    let unwritable = |entry, index, message| EvalError::Unwritable {
        what: "detections",
        entry,
        index,
        message,
    };
    let mut detections = Vec::with_capacity(det.detections.len());
    for (i, d) in det.detections.iter().enumerate() {
        if !d.score.is_finite() {
            return Err(unwritable(
                "detection",
                i,
                format!("has score {}, which must be a finite number", d.score),
            ));
        }
        let (r, t, f, bbox) = (
            d.pose.rows(),
            d.pose.t_array(),
            d.focal_px,
            d.bbox.to_array(),
        );
        check_pose(r, t, f, bbox).map_err(|m| unwritable("detection", i, m))?;
        check_confidence(d.confidence).map_err(|m| unwritable("detection", i, m))?;
        detections.push(RawDetection {
            model: d.model.clone(),
            score: d.score,
            confidence: d.confidence,
            r,
            t,
            f,
            bbox,
        });
    }
    if let Some((i, (stage, ms))) = det
        .timings_ms
        .iter()
        .enumerate()
        .find(|(_, (_, ms))| !ms.is_finite())
    {
        return Err(unwritable(
            "timing",
            i,
            format!("(stage \"{stage}\") is {ms} ms, which must be a finite number"),
        ));
    }
    let raw = RawDetections {
        detections,
        timings_ms: det.timings_ms.clone(),
        focal_source: det.focal_source.clone(),
        stopped: det.stopped,
    };
    serde_json::to_string_pretty(&raw).map_err(|e| unwritable("detection", 0, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Vector3, exp_so3};

    const GT: &str = r#"{"image": "0001.png", "width": 640, "height": 480,
      "objects": [{"model": "lack.glb", "R": [[1,0,0],[0,1,0],[0,0,1]], "t": [0.0, 0.1, 3.0],
                   "f": 700.0, "bbox": [10, 20, 110, 220], "visible_fraction": 0.75}]}"#;

    /// Found by the fuzz smoke tier (fuzz_contract): a long decimal score read, written and read
    /// back changed in its last bit, because serde_json's default float parser is not correctly
    /// rounded for every input (the `float_roundtrip` feature makes it so).
    #[test]
    fn a_long_decimal_score_survives_the_round_trip_exactly() {
        let text = r#"{"detections": [{"model": "lack.glb", "score": 555555555555555555555555555555555.7,
            "R": [[1, 0, 0], [0, 0, -1], [0, 1, 0]], "t": [0.1, 0.0, 2.0], "f": 700.0,
            "bbox": [1, 2, 3, 4]}], "timings_ms": {}}"#;
        let det = read_detections(text.as_bytes(), "fuzz.json").unwrap();
        assert_eq!(
            det.detections[0].score,
            555555555555555555555555555555555.7_f64
        );
        let back =
            read_detections(write_detections(&det).unwrap().as_bytes(), "back.json").unwrap();
        assert_eq!(back.detections[0].score, det.detections[0].score);
    }

    #[test]
    fn the_design_example_reads_and_round_trips() {
        let gt = read_ground_truth(GT.as_bytes(), "0001.json").unwrap();
        assert_eq!(gt.image, "0001.png");
        assert_eq!((gt.width, gt.height), (640, 480));
        let o = &gt.objects[0];
        assert_eq!(o.pose.translation, Vector3::new(0.0, 0.1, 3.0));
        assert_eq!(
            o.bbox,
            BBox {
                x0: 10.0,
                y0: 20.0,
                x1: 110.0,
                y1: 220.0
            }
        );
        assert_eq!(
            read_ground_truth(write_ground_truth(&gt).unwrap().as_bytes(), "x").unwrap(),
            gt
        );
        // The writer uses the contract's key names.
        let v: serde_json::Value = serde_json::from_str(&write_ground_truth(&gt).unwrap()).unwrap();
        let keys: Vec<_> = v["objects"][0]
            .as_object()
            .unwrap()
            .keys()
            .cloned()
            .collect();
        assert_eq!(keys, ["R", "bbox", "f", "model", "t", "visible_fraction"]);
    }

    #[test]
    fn detections_round_trip_and_timings_are_optional() {
        let pose = ModelToCamera::new(
            exp_so3(&Vector3::new(0.2, -0.4, 0.1)),
            Vector3::new(0.1, 0.0, 4.0),
        )
        .unwrap();
        let mut timings = BTreeMap::new();
        timings.insert("edges".to_owned(), 12.5);
        let d = Detections {
            detections: vec![Detection {
                model: "a.glb".into(),
                score: 1.5,
                pose,
                focal_px: 800.0,
                bbox: BBox {
                    x0: 1.0,
                    y0: 2.0,
                    x1: 3.0,
                    y1: 4.0,
                },
                confidence: Some(0.25),
            }],
            timings_ms: timings,
            focal_source: Some("exif".into()),
            stopped: true,
        };
        let back = read_detections(write_detections(&d).unwrap().as_bytes(), "d.json").unwrap();
        assert_eq!(back.timings_ms, d.timings_ms);
        assert!(back.stopped, "a stopped run reads back stopped");
        assert!(
            !read_detections(br#"{"detections": []}"#, "e.json")
                .unwrap()
                .stopped
        );
        assert!(
            (back.detections[0].pose.rotation - pose.rotation)
                .abs()
                .max()
                < 1e-12
        );
        let none = read_detections(br#"{"detections": []}"#, "e.json").unwrap();
        assert!(none.detections.is_empty() && none.timings_ms.is_empty());
    }

    #[test]
    fn errors_name_the_file_and_the_problem() {
        let missing = GT.replace("\"R\"", "\"Q\"");
        let e = read_ground_truth(missing.as_bytes(), "0007.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("0007.json") && e.contains("missing field `R`"),
            "{e}"
        );
        let wrong = GT.replace("\"f\": 700.0", "\"f\": \"seven hundred\"");
        let e = read_ground_truth(wrong.as_bytes(), "0008.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("0008.json") && e.contains("invalid type"), "{e}");
        let not_rot = GT.replace("[[1,0,0]", "[[2,0,0]");
        let e = read_ground_truth(not_rot.as_bytes(), "0009.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("0009.json") && e.contains("object 0") && e.contains("not a rotation"),
            "{e}"
        );
        let huge = GT.replace("3.0]", "3e9]");
        let e = read_ground_truth(huge.as_bytes(), "a.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("translation"), "{e}");
        let overflow = GT.replace("3.0]", "1e400]");
        assert!(read_ground_truth(overflow.as_bytes(), "b.json").is_err());
        let inverted = GT.replace("[10, 20, 110, 220]", "[110, 20, 10, 220]");
        assert!(
            read_ground_truth(inverted.as_bytes(), "c.json")
                .unwrap_err()
                .to_string()
                .contains("bbox")
        );
        let e = read_detections(b"{\"detections\": [", "0003.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("0003.json") && e.contains("detections"), "{e}");
        let nan_score = r#"{"detections": [{"model": "a", "score": null, "R": [[1,0,0],[0,1,0],[0,0,1]], "t": [0,0,1], "f": 1, "bbox": [0,0,1,1]}]}"#;
        assert!(
            read_detections(nan_score.as_bytes(), "n.json")
                .unwrap_err()
                .to_string()
                .contains("n.json")
        );
    }

    #[test]
    fn writers_refuse_nan_and_what_the_readers_refuse() {
        let gt = read_ground_truth(GT.as_bytes(), "0001.json").unwrap();
        let det = |f: &dyn Fn(&mut Detections)| {
            let mut d = Detections {
                detections: vec![Detection {
                    model: "a.glb".into(),
                    score: 1.0,
                    pose: gt.objects[0].pose,
                    focal_px: 700.0,
                    bbox: gt.objects[0].bbox,
                    confidence: None,
                }],
                timings_ms: BTreeMap::new(),
                focal_source: None,
                stopped: false,
            };
            f(&mut d);
            write_detections(&d)
        };
        assert!(det(&|_| {}).is_ok());
        // The pose's fields are public: a NaN can get in there, and must not get out as `null`.
        let e = det(&|d| d.detections[0].pose.translation.x = f64::NAN).unwrap_err();
        assert!(
            matches!(
                &e,
                EvalError::Unwritable {
                    entry: "detection",
                    index: 0,
                    ..
                }
            ),
            "{e}"
        );
        assert!(
            e.to_string().contains("NaN or infinite number in R or t"),
            "{e}"
        );
        assert!(det(&|d| d.detections[0].pose.rotation[(0, 0)] = f64::NAN).is_err());
        assert!(
            det(&|d| d.detections[0].pose.rotation[(0, 0)] = 2.0)
                .unwrap_err()
                .to_string()
                .contains("not a rotation")
        );
        assert!(
            det(&|d| d.detections[0].score = f64::NAN)
                .unwrap_err()
                .to_string()
                .contains("score NaN")
        );
        for bad in [f64::NAN, -0.1, 1.5] {
            assert!(
                det(&|d| d.detections[0].confidence = Some(bad))
                    .unwrap_err()
                    .to_string()
                    .contains("confidence"),
                "{bad}"
            );
        }
        assert!(det(&|d| d.detections[0].confidence = Some(1.0)).is_ok());
        assert!(
            det(&|d| d.detections[0].focal_px = f64::INFINITY)
                .unwrap_err()
                .to_string()
                .contains("focal length")
        );
        assert!(
            det(&|d| d.detections[0].bbox.x1 = f64::NAN)
                .unwrap_err()
                .to_string()
                .contains("bbox")
        );
        let e = det(&|d| {
            d.timings_ms.insert("hog".into(), f64::NAN);
        })
        .unwrap_err();
        assert!(
            e.to_string().contains("timing 0 (stage \"hog\") is NaN ms"),
            "{e}"
        );
        let mut bad = gt.clone();
        bad.objects[0].visible_fraction = f64::NAN;
        assert!(
            write_ground_truth(&bad)
                .unwrap_err()
                .to_string()
                .contains("visible_fraction NaN")
        );
        let mut bad = gt.clone();
        bad.objects[0].pose.translation.z = 1e7;
        assert!(
            write_ground_truth(&bad)
                .unwrap_err()
                .to_string()
                .contains("beyond the limit")
        );
        let mut bad = gt.clone();
        bad.width = 0;
        assert!(
            write_ground_truth(&bad)
                .unwrap_err()
                .to_string()
                .contains("zero side")
        );
        // No output of a writer ever holds `null` or a non-number.
        assert!(!write_ground_truth(&gt).unwrap().contains("null"));
    }

    #[test]
    fn iou_by_hand() {
        let a = BBox {
            x0: 0.0,
            y0: 0.0,
            x1: 10.0,
            y1: 10.0,
        };
        let b = BBox {
            x0: 5.0,
            y0: 0.0,
            x1: 15.0,
            y1: 10.0,
        };
        assert!((a.iou(&b) - 50.0 / 150.0).abs() < 1e-15);
        assert_eq!(a.iou(&a), 1.0);
        assert_eq!(
            a.iou(&BBox {
                x0: 20.0,
                y0: 20.0,
                x1: 30.0,
                y1: 30.0
            }),
            0.0
        );
    }
}
