//! The second domain in the test suite: one scene per catalog model path-traced by Mitsuba 3
//! (`scripts/pathtraced.sh tests tests/data/pathtraced`: seed 7201, validation photographs, area
//! light or sun, BSDF materials, occluders, depth of field, noise, JPEG), committed as JPEG with its
//! ground truth. `finepose detect` runs on each with the true focal length, as a user would; the top
//! detection is compared with the truth by the symmetric Eq. 9, and its confidence with the outcome.
//! The floors are the measurement when the test was written (the pipeline is deterministic): a
//! change that loses a pose on images finepose did not render fails here.
#![cfg(not(target_arch = "wasm32"))]

use std::path::Path;
use std::process::Command;

use finepose::eval::contract::{read_detections, read_ground_truth};
use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::model::catalog::catalog;
use finepose::score::confidence::FOUND_CONFIDENCE;

/// Correct tops (symmetric Eq. 9 below 0.1) of the nine scenes through the CLI, as measured: 5
/// (billy 0.015, frosta 0.004, lack 0.004, linnmon 0.014, lisabo_round 0.003; ivar_chair 0.159,
/// kallax 0.215, malm 0.125, micke 0.646 wrong). The models are the `.glb` files `finepose models`
/// writes (f32 positions), as a user has them; the in-memory catalog meshes gave 6 (ivar_chair 0.011).
const CORRECT_FLOOR: usize = 5;

/// Wrong tops at or above [`FOUND_CONFIDENCE`], as measured: 1 (kallax, 0.65; a calibrated
/// confidence of 0.65 is wrong about a third of the time, so one is what the calibration predicts).
const WRONG_FOUND_CEILING: usize = 1;

struct Outcome {
    model: String,
    error: f64,
    confidence: f64,
}

fn run_scenes() -> Vec<Outcome> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pathtraced");
    let work = std::env::temp_dir().join(format!("finepose-pathtraced-{}", std::process::id()));
    let models_dir = work.join("models");
    let bin = env!("CARGO_BIN_EXE_finepose");
    let status = Command::new(bin)
        .args(["models", "--out"])
        .arg(&models_dir)
        .output()
        .expect("finepose models");
    assert!(status.status.success(), "finepose models failed");
    let models = catalog();
    let mut runs = Vec::new();
    for i in 0..models.len() {
        let stem = format!("{i:04}");
        let gt = read_ground_truth(
            &std::fs::read(dir.join("gt").join(format!("{stem}.json"))).expect("ground truth"),
            &stem,
        )
        .expect("valid ground truth");
        let out = work.join(format!("{stem}.json"));
        // Two at a time (the machines have two cores).
        let child = Command::new(bin)
            .arg("detect")
            .arg("--model")
            .arg(models_dir.join(&gt.objects[0].model))
            .arg("--image")
            .arg(dir.join("images").join(&gt.image))
            .args(["--focal", &gt.objects[0].focal_px.to_string(), "--out"])
            .arg(&out)
            .spawn()
            .expect("finepose detect");
        runs.push((stem, gt, out, child));
        if runs.len() % 2 == 0 {
            let n = runs.len();
            for r in &mut runs[n - 2..] {
                assert!(
                    r.3.wait().expect("wait").success(),
                    "finepose detect failed on {}",
                    r.0
                );
            }
        }
    }
    let mut out = Vec::new();
    for (stem, gt, path, mut child) in runs {
        assert!(
            child.wait().expect("wait").success(),
            "finepose detect failed on {stem}"
        );
        let det = read_detections(&std::fs::read(&path).expect("detections"), &stem)
            .expect("valid detections");
        let o = &gt.objects[0];
        let m = models
            .iter()
            .find(|m| format!("{}.glb", m.name) == o.model)
            .expect("a catalog model");
        let top = det.detections.first().expect("a detection");
        let sym = detect_symmetry(&m.mesh);
        let error = symmetric_pose_error(m.mesh.positions(), &sym, &top.pose, &o.pose);
        let confidence = top.confidence.expect("a confidence");
        eprintln!(
            "{stem} {}: top error {error:.3}, confidence {confidence:.3}",
            o.model
        );
        assert!(
            (0.0..=1.0).contains(&confidence),
            "confidence {confidence} outside [0, 1]"
        );
        out.push(Outcome {
            model: o.model.clone(),
            error,
            confidence,
        });
    }
    let _ = std::fs::remove_dir_all(&work);
    out
}

#[test]
fn path_traced_scenes_of_every_catalog_model() {
    let outcomes = run_scenes();
    let correct = outcomes.iter().filter(|o| o.error < 0.1).count();
    eprintln!("{correct} of {} tops correct", outcomes.len());
    assert!(
        correct >= CORRECT_FLOOR,
        "{correct} of {} path-traced scenes correct, below the floor of {CORRECT_FLOOR}",
        outcomes.len()
    );
    // What the page calls found is mostly right, and the confidence ranks right above wrong.
    let wrong_found: Vec<_> = outcomes
        .iter()
        .filter(|o| o.error >= 0.1 && o.confidence >= FOUND_CONFIDENCE)
        .map(|o| {
            format!(
                "{} (Eq. 9 {:.3}, confidence {:.3})",
                o.model, o.error, o.confidence
            )
        })
        .collect();
    assert!(
        wrong_found.len() <= WRONG_FOUND_CEILING,
        "wrong tops called found: {}",
        wrong_found.join(", ")
    );
    let mean = |right: bool| {
        let c: Vec<f64> = outcomes
            .iter()
            .filter(|o| (o.error < 0.1) == right)
            .map(|o| o.confidence)
            .collect();
        c.iter().sum::<f64>() / c.len().max(1) as f64
    };
    assert!(
        mean(true) > mean(false),
        "the correct tops' mean confidence {:.3} is not above the wrong ones' {:.3}",
        mean(true),
        mean(false)
    );
}
