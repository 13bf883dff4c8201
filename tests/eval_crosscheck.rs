//! Cross-check of the evaluator against an independent numpy implementation
//! (tests/crosscheck/eval_check.py): a random set of ground-truth and detection files, with ties,
//! duplicates, wrong models, misses and missing detection files, evaluated by both; every figure
//! must agree within 1e-6.
//!
//! The Python interpreter is `$FINEPOSE_PYTHON` (default `python3`) and must have numpy; the
//! project's test command sets it to its venv. Without numpy this test fails, on purpose.
#![cfg(not(target_arch = "wasm32"))] // native tests (files, processes); tests/wasm.rs runs in Node

use finepose::eval::{
    BBox, Detection, Detections, EvalModel, EvalOptions, GroundTruth, GtObject, SymmetryKind,
    VerticalSymmetry, dataset, evaluate, write_detections, write_ground_truth,
};
use finepose::geometry::camera::{ModelToCamera, Orbit};
use finepose::geometry::{Point3, Vector3, exp_so3};
use finepose::rng::Pcg32;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

fn random_model(rng: &mut Pcg32, order: u32) -> EvalModel {
    // A k-fold symmetric cloud: random points turned k times about x = 0.1, z = -0.05.
    let (ax, az) = (0.1, -0.05);
    let mut vertices = vec![];
    for _ in 0..12 {
        let p = Vector3::new(
            rng.uniform(-0.5, 0.5),
            rng.uniform(0.0, 0.8),
            rng.uniform(-0.4, 0.4),
        );
        for j in 0..order {
            let r = finepose::geometry::axis_angle(
                &Vector3::y(),
                std::f64::consts::TAU * j as f64 / order as f64,
            );
            vertices.push(Point3::from(Vector3::new(ax, 0.0, az) + r * p));
        }
    }
    let kind = if order > 1 {
        SymmetryKind::Discrete(order)
    } else {
        SymmetryKind::None
    };
    EvalModel {
        vertices,
        symmetry: VerticalSymmetry {
            kind,
            axis_x: ax,
            axis_z: az,
        },
    }
}

fn random_box(rng: &mut Pcg32) -> BBox {
    let (x, y) = (rng.uniform(0.0, 500.0), rng.uniform(0.0, 350.0));
    BBox {
        x0: x,
        y0: y,
        x1: x + rng.uniform(40.0, 140.0),
        y1: y + rng.uniform(40.0, 130.0),
    }
}

fn jitter_box(rng: &mut Pcg32, b: &BBox, px: f64) -> BBox {
    let mut d = || rng.uniform(-px, px);
    let (x0, y0) = (b.x0 + d(), b.y0 + d());
    BBox {
        x0,
        y0,
        x1: (b.x1 + d()).max(x0),
        y1: (b.y1 + d()).max(y0),
    }
}

fn perturbed(rng: &mut Pcg32, pose: &ModelToCamera, scale: f64) -> ModelToCamera {
    let w = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * scale;
    let dt = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * scale * 2.0;
    ModelToCamera {
        rotation: exp_so3(&w) * pose.rotation,
        translation: pose.translation + dt,
    }
}

fn write_set(dir: &Path, rng: &mut Pcg32, names: &[String]) {
    std::fs::create_dir_all(dir.join("gt")).unwrap();
    std::fs::create_dir_all(dir.join("det")).unwrap();
    for i in 0..16 {
        let mut objects = vec![];
        for _ in 0..(1 + rng.below(2)) {
            let model = names[rng.below(names.len() as u32) as usize].clone();
            let pose = ModelToCamera::look_at(&Orbit {
                elevation_deg: rng.uniform(5.0, 45.0),
                azimuth_deg: rng.uniform(-180.0, 180.0),
                roll_deg: rng.uniform(-4.0, 4.0),
                distance_m: rng.uniform(2.0, 5.0),
                target: Point3::new(rng.uniform(-0.5, 0.5), 0.3, rng.uniform(-0.5, 0.5)),
            });
            objects.push(GtObject {
                model,
                pose,
                focal_px: 700.0,
                bbox: random_box(rng),
                visible_fraction: rng.uniform(0.4, 1.0),
            });
        }
        let gt = GroundTruth {
            image: format!("{i:04}.png"),
            width: 640,
            height: 480,
            objects,
        };
        std::fs::write(
            dir.join("gt").join(format!("{i:04}.json")),
            write_ground_truth(&gt).unwrap(),
        )
        .unwrap();
        if rng.chance(0.1) {
            continue; // no detection file for this image
        }
        let mut detections = vec![];
        for o in &gt.objects {
            for _ in 0..(1 + rng.below(2)) {
                // Errors from about 0.005 to 0.4; a symmetric turn now and then.
                let scale = [0.002, 0.01, 0.03, 0.08][rng.below(4) as usize];
                let mut pose = perturbed(rng, &o.pose, scale);
                if rng.chance(0.3) {
                    // Half a turn about the models' symmetry axis (equivalent for the 2- and 4-fold models).
                    pose = VerticalSymmetry {
                        kind: SymmetryKind::None,
                        axis_x: 0.1,
                        axis_z: -0.05,
                    }
                    .turned(&pose, std::f64::consts::PI);
                }
                let model = if rng.chance(0.15) {
                    names[rng.below(names.len() as u32) as usize].clone()
                } else {
                    o.model.clone()
                };
                let px = [2.0, 10.0, 40.0][rng.below(3) as usize];
                let bbox = jitter_box(rng, &o.bbox, px);
                // Scores on a coarse grid so that ties happen.
                let score = (rng.uniform(0.0, 2.0) * 5.0).round() / 5.0;
                detections.push(Detection {
                    model,
                    score,
                    pose,
                    focal_px: 700.0,
                    bbox,
                    confidence: None,
                });
            }
        }
        if rng.chance(0.3) {
            // A stray detection where nothing is.
            let pose = ModelToCamera::look_at(&Orbit::default());
            detections.push(Detection {
                model: names[0].clone(),
                score: 1.0,
                pose,
                focal_px: 700.0,
                bbox: random_box(rng),
                confidence: None,
            });
        }
        let det = Detections {
            detections,
            timings_ms: BTreeMap::new(),
            focal_source: None,
            stopped: false,
        };
        std::fs::write(
            dir.join("det").join(format!("{i:04}.json")),
            write_detections(&det).unwrap(),
        )
        .unwrap();
    }
}

fn assert_close(rust: &serde_json::Value, python: &serde_json::Value, path: &str) {
    match (rust, python) {
        (serde_json::Value::Object(a), serde_json::Value::Object(b)) => {
            for (k, v) in b {
                let r = a.get(k).unwrap_or_else(|| panic!("Rust lacks {path}/{k}"));
                assert_close(r, v, &format!("{path}/{k}"));
            }
        }
        (serde_json::Value::Number(a), serde_json::Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            assert!((a - b).abs() <= 1e-6, "{path}: Rust {a} vs numpy {b}");
        }
        (a, b) => assert_eq!(a, b, "{path}"),
    }
}

#[test]
#[ignore = "needs Python with numpy (the test venv); scripts/test.sh runs it"]
fn rust_and_numpy_agree_on_a_random_set() {
    let python = std::env::var("FINEPOSE_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/crosscheck/eval_check.py");
    for seed in [1u64, 2, 3] {
        let dir = std::env::temp_dir().join(format!(
            "finepose-eval-crosscheck-{}-{seed}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        let mut rng = Pcg32::new(seed, 7);
        let names: Vec<String> = ["chair.glb", "lack.glb", "stool.glb"]
            .map(String::from)
            .to_vec();
        let models: BTreeMap<String, EvalModel> = names
            .iter()
            .zip([1, 4, 2])
            .map(|(n, k)| (n.clone(), random_model(&mut rng, k)))
            .collect();
        write_set(&dir, &mut rng, &names);
        let models_json: serde_json::Map<String, serde_json::Value> = models
            .iter()
            .map(|(n, m)| {
                let v: Vec<[f64; 3]> = m.vertices.iter().map(|p| [p.x, p.y, p.z]).collect();
                let order = match m.symmetry.kind {
                    SymmetryKind::Discrete(k) => k,
                    _ => 1,
                };
                (n.clone(), serde_json::json!({"vertices": v, "order": order, "axis": [m.symmetry.axis_x, m.symmetry.axis_z]}))
            })
            .collect();
        std::fs::write(
            dir.join("models.json"),
            serde_json::Value::Object(models_json).to_string(),
        )
        .unwrap();

        let images = dataset::read_dataset(&dir, &dir.join("det")).unwrap();
        let report = evaluate(&images, &models, EvalOptions { symmetric: true }).unwrap();
        let rust = report.to_json();

        let out = Command::new(&python)
            .arg(&script)
            .args(["--gt".as_ref(), dir.as_os_str(), "--det".as_ref(), dir.join("det").as_os_str()])
            .args(["--models".as_ref(), dir.join("models.json").as_os_str(), "--symmetric".as_ref()])
            .output()
            .unwrap_or_else(|e| panic!("could not run {python} ({e}): run the project's test command, or set FINEPOSE_PYTHON to a Python with numpy"));
        assert!(
            out.status.success(),
            "{python} {} failed (numpy missing? run the project's test command, which sets FINEPOSE_PYTHON to its venv): {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let py: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_close(&rust, &py, &format!("seed {seed}"));
        // The set must exercise something: some but not all detections right at 0.1.
        let m = &rust["mean"];
        let ap = m["AP_pose@0.1"].as_f64().unwrap();
        assert!(
            ap > 0.05 && ap < 0.95,
            "seed {seed}: AP_pose@0.1 = {ap}; the random set is too easy or too hard"
        );
        assert!(
            m["AP_pose_sym@0.1"].as_f64().unwrap() > ap,
            "seed {seed}: symmetry should help on the turned detections"
        );
        let finite_medians = rust["per_model"]
            .as_object()
            .unwrap()
            .values()
            .filter(|f| f["median_err"].is_number())
            .count();
        assert!(
            finite_medians >= 2,
            "seed {seed}: too few finite medians to compare"
        );
        eprintln!("seed {seed}: {}", serde_json::to_string(m).unwrap());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
