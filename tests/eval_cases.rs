//! Hand cases of the evaluator through its public API: symmetry in the figures, missing and
//! malformed detection files, and the CLI's error for a malformed file.
#![cfg(not(target_arch = "wasm32"))] // native tests (files, processes); tests/wasm.rs runs in Node

use finepose::eval::{
    BBox, Detection, Detections, EvalImage, EvalModel, EvalOptions, GroundTruth, GtObject,
    SymmetryKind, dataset, evaluate, write_detections, write_ground_truth,
};
use finepose::geometry::Point3;
use finepose::geometry::camera::{ModelToCamera, Orbit};
use finepose::model::mesh::Mesh;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A square table: a 0.8 m top (0.05 thick) on four 0.06 m legs, 0.75 m tall, centred on the origin.
fn square_table() -> Mesh {
    let mut p = vec![];
    let mut t = vec![];
    let mut cuboid = |x0: f64, x1: f64, y0: f64, y1: f64, z0: f64, z1: f64| {
        let b = p.len() as u32;
        for i in 0..8 {
            p.push(Point3::new(
                if i & 1 == 0 { x0 } else { x1 },
                if i & 2 == 0 { y0 } else { y1 },
                if i & 4 == 0 { z0 } else { z1 },
            ));
        }
        for tri in [
            [0, 1, 3],
            [0, 3, 2],
            [4, 6, 7],
            [4, 7, 5],
            [0, 4, 5],
            [0, 5, 1],
            [2, 3, 7],
            [2, 7, 6],
            [0, 2, 6],
            [0, 6, 4],
            [1, 5, 7],
            [1, 7, 3],
        ] {
            t.push(tri.map(|i: u32| i + b));
        }
    };
    cuboid(-0.4, 0.4, 0.7, 0.75, -0.4, 0.4);
    for (x, z) in [(-0.33, -0.33), (0.33, -0.33), (0.33, 0.33), (-0.33, 0.33)] {
        cuboid(x - 0.03, x + 0.03, 0.0, 0.7, z - 0.03, z + 0.03);
    }
    Mesh::new(p, t, vec![], vec![]).unwrap()
}

fn bbox() -> BBox {
    BBox {
        x0: 200.0,
        y0: 100.0,
        x1: 400.0,
        y1: 300.0,
    }
}

fn truth(name: &str) -> GroundTruth {
    let pose = ModelToCamera::look_at(&Orbit {
        target: Point3::new(0.0, 0.4, 0.0),
        ..Orbit::default()
    });
    GroundTruth {
        image: name.to_owned(),
        width: 640,
        height: 480,
        objects: vec![GtObject {
            model: "table.glb".into(),
            pose,
            focal_px: 700.0,
            bbox: bbox(),
            visible_fraction: 1.0,
        }],
    }
}

#[test]
fn a_quarter_turn_of_a_square_table_is_right_only_with_symmetry() {
    let mesh = square_table();
    let model = EvalModel::from_mesh(&mesh, None);
    assert_eq!(model.symmetry.kind, SymmetryKind::Discrete(4));
    let gt = truth("0001.png");
    let turned = model
        .symmetry
        .turned(&gt.objects[0].pose, std::f64::consts::FRAC_PI_2);
    let det = Detection {
        model: "table.glb".into(),
        score: 1.0,
        pose: turned,
        focal_px: 700.0,
        bbox: bbox(),
        confidence: None,
    };
    let images = vec![EvalImage {
        truth: gt,
        detections: Detections {
            detections: vec![det],
            timings_ms: BTreeMap::new(),
            focal_source: None,
            stopped: false,
        },
    }];
    let models = BTreeMap::from([("table.glb".to_owned(), model)]);

    let sym = evaluate(&images, &models, EvalOptions { symmetric: true }).unwrap();
    let f = &sym.per_model["table.glb"];
    assert!(f.median_err < 1e-12, "{}", f.median_err);
    assert_eq!(f.ap_pose_sym, Some([1.0, 1.0]));
    assert_eq!(
        f.ap_pose,
        [0.0, 0.0, 0.0],
        "the plain figures must not see the symmetry"
    );
    assert_eq!(f.ap_bbox, [1.0, 1.0]);
    assert_eq!(f.top1, 1.0);

    let plain = evaluate(&images, &models, EvalOptions { symmetric: false }).unwrap();
    let f = &plain.per_model["table.glb"];
    assert!(f.median_err > 0.2, "{}", f.median_err);
    assert_eq!(f.ap_pose_sym, None);
    assert_eq!(f.top1, 0.0);
    let json = plain.to_json();
    assert!(
        json["mean"]["AP_pose_sym@0.1"].is_null()
            && json["per_model"]["table.glb"]["AP_pose@0.05"] == 0.0
    );
    for key in [
        "AP_pose@0.05",
        "AP_pose@0.1",
        "AP_pose@0.2",
        "AP_bbox@0.5",
        "AP_bbox@0.8",
        "median_err",
        "top1@0.1",
        "AP_pose_sym@0.05",
        "AP_pose_sym@0.1",
    ] {
        assert!(json["mean"].get(key).is_some(), "missing key {key}");
    }
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("finepose-eval-cases-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("gt")).unwrap();
    std::fs::create_dir_all(d.join("det")).unwrap();
    d
}

#[test]
fn a_missing_detection_file_is_no_detections() {
    let d = scratch("missing");
    for name in ["0001", "0002"] {
        std::fs::write(
            d.join("gt").join(format!("{name}.json")),
            write_ground_truth(&truth(&format!("{name}.png"))).unwrap(),
        )
        .unwrap();
    }
    let gt = truth("0001.png");
    let perfect = Detection {
        model: "table.glb".into(),
        score: 2.0,
        pose: gt.objects[0].pose,
        focal_px: 700.0,
        bbox: bbox(),
        confidence: None,
    };
    std::fs::write(
        d.join("det/0001.json"),
        write_detections(&Detections {
            detections: vec![perfect],
            timings_ms: BTreeMap::new(),
            focal_source: None,
            stopped: false,
        })
        .unwrap(),
    )
    .unwrap();
    let images = dataset::read_dataset(&d, &d.join("det")).unwrap();
    assert_eq!(images.len(), 2);
    assert_eq!(images[0].detections.detections.len(), 1);
    assert!(images[1].detections.detections.is_empty());
    let models = BTreeMap::from([(
        "table.glb".to_owned(),
        EvalModel::from_mesh(&square_table(), None),
    )]);
    let r = evaluate(&images, &models, EvalOptions::default()).unwrap();
    let f = &r.per_model["table.glb"];
    // One of two objects found, first in the ranking: AP = 1/2; the image without detections
    // is an infinite top-1 error, so the median of {0, ∞} is ∞ (null in JSON).
    assert_eq!(f.ap_pose, [0.5, 0.5, 0.5]);
    assert_eq!(f.median_err, f64::INFINITY);
    assert_eq!(f.top1, 0.5);
    assert!(r.to_json()["per_model"]["table.glb"]["median_err"].is_null());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_malformed_detection_file_is_an_error_naming_it() {
    let d = scratch("malformed");
    std::fs::write(
        d.join("gt/0001.json"),
        write_ground_truth(&truth("0001.png")).unwrap(),
    )
    .unwrap();
    std::fs::write(
        d.join("det/0001.json"),
        r#"{"detections": [{"model": "table.glb", "score": 1.0}]}"#,
    )
    .unwrap();
    let e = dataset::read_dataset(&d, &d.join("det"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("0001.json") && e.contains("detections") && e.contains("missing field `R`"),
        "{e}"
    );

    // The CLI says the same on stderr, with a failing exit code.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_finepose"))
        .args(["eval", "--gt"])
        .arg(&d)
        .arg("--det")
        .arg(d.join("det"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("det/0001.json") && stderr.contains("missing field `R`"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn an_empty_ground_truth_folder_is_an_error() {
    let d = scratch("empty");
    let e = dataset::read_dataset(&d, &d.join("det"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no ground-truth files"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}
