//! The second domain in the test suite: one scene per catalog model path-traced by Mitsuba 3
//! (`scripts/pathtraced.sh tests tests/data/pathtraced`: seed 7201, validation photographs, area
//! light or sun, BSDF materials, occluders, depth of field, noise, JPEG), committed as JPEG with its
//! ground truth. The whole session runs on each with the true focal length; the top detection is
//! compared with the truth by the symmetric Eq. 9, and every detection's confidence with the
//! outcome. The floors are the measurement when the test was written (the session is
//! deterministic): a change that loses a pose on images finepose did not render fails here.
#![cfg(not(target_arch = "wasm32"))]

use finepose::eval::contract::read_ground_truth;
use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::image::decode::{DecodeLimits, decode_image};
use finepose::model::catalog::catalog;
use finepose::score::confidence::FOUND_CONFIDENCE;
use finepose::session::{Session, SessionOptions};

/// Correct tops (symmetric Eq. 9 below 0.1) of the nine scenes, as measured: 6 (billy, frosta,
/// ivar_chair, lack, linnmon, lisabo_round; kallax 0.215, malm 0.594, micke 3.297 wrong).
const CORRECT_FLOOR: usize = 6;

struct Outcome {
    model: String,
    error: f64,
    confidence: f64,
}

fn run_scenes() -> Vec<Outcome> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pathtraced");
    let models = catalog();
    let mut out = Vec::new();
    for i in 0..models.len() {
        let stem = format!("{i:04}");
        let gt = read_ground_truth(
            &std::fs::read(dir.join("gt").join(format!("{stem}.json"))).expect("ground truth"),
            &stem,
        )
        .expect("valid ground truth");
        let o = &gt.objects[0];
        let m = models
            .iter()
            .find(|m| format!("{}.glb", m.name) == o.model)
            .expect("a catalog model");
        let photo = decode_image(
            &std::fs::read(dir.join("images").join(&gt.image)).expect("image"),
            &DecodeLimits::default(),
        )
        .expect("decode");
        let options = SessionOptions {
            focal_px: Some(o.focal_px),
            ..SessionOptions::default()
        };
        let mut session = Session::new(m.mesh.clone(), photo, options).expect("session");
        let det = session.run(|_| {}).expect("run");
        let top = det.detections.first().expect("a detection");
        let sym = detect_symmetry(&m.mesh);
        let error = symmetric_pose_error(m.mesh.positions(), &sym, &top.pose, &o.pose);
        let confidence = top.confidence.expect("a confidence");
        eprintln!(
            "{stem} {}: top error {error:.3}, confidence {confidence:.3}",
            o.model
        );
        out.push(Outcome {
            model: o.model.clone(),
            error,
            confidence,
        });
    }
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
    // What the page calls found must be right: no wrong top at or above the line.
    for o in &outcomes {
        assert!(
            o.error < 0.1 || o.confidence < FOUND_CONFIDENCE,
            "{}: a wrong top (Eq. 9 {:.3}) with confidence {:.3}",
            o.model,
            o.error,
            o.confidence
        );
    }
}
