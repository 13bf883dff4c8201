//! Experiment: would turning the best refined poses about the model's vertical axis (glTF +y,
//! through the model's box centre) and refining the turned poses find the truth, and would the
//! verification prefer it? Per scene: the session's top (error, score); then for each of the first
//! `P` verified candidates (by score) and each turn k·30°, k = 1..11, a session started from the
//! turned pose ([`SessionOptions::initial`], nothing else refined) reports the refined pose first:
//! its error and verification score. The best-scoring pose over the top and all turns is the answer.
//! `yaw_oracle SCENES N [P]` (f known)
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::geometry::camera::ModelToCamera;
use finepose::session::{Session, SessionOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let parents: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(3);
    let (mut base_ok, mut oracle_ok, mut reach) = (0, 0, 0);
    for i in 0..n {
        let Some(common::SceneCase {
            stem,
            object: o,
            mesh,
            photo,
        }) = common::load_scene(dir, i)
        else {
            break;
        };
        let sym = detect_symmetry(&mesh);
        let err = |p: &ModelToCamera| symmetric_pose_error(mesh.positions(), &sym, p, &o.pose);
        // The session's own turns off: the base is the session without them, and each turned start is
        // refined alone.
        let opts = SessionOptions {
            focal_px: Some(o.focal_px),
            turn_parents: 0,
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo.clone(), opts.clone()).unwrap();
        s.run(|_| {}).unwrap();
        let top = s
            .result()
            .unwrap()
            .detections
            .first()
            .map(|d| (err(&d.pose), d.score))
            .unwrap_or((f64::INFINITY, f64::NEG_INFINITY));
        let mut verified: Vec<_> = s
            .scored()
            .iter()
            .filter(|c| c.coverage.is_some())
            .cloned()
            .collect();
        verified.sort_by(|a, b| b.coverage.unwrap().total_cmp(&a.coverage.unwrap()));
        let centre = mesh.bounds().centre();
        let mut best = top;
        let mut best_turn_err = f64::INFINITY;
        for (pi, c) in verified.iter().take(parents).enumerate() {
            for k in 1..12 {
                let turned = c
                    .proposal
                    .pose
                    .turned_about_vertical(&centre, (k as f64 * 30.0).to_radians());
                let o2 = SessionOptions {
                    initial: Some((turned, c.proposal.focal_px)),
                    score_top: 1,
                    full_top: 1,
                    refine_top: 1,
                    report_top: 1,
                    ..opts.clone()
                };
                let mut s2 = Session::new(mesh.clone(), photo.clone(), o2).unwrap();
                s2.run(|_| {}).unwrap();
                let Some(det) = s2.result().unwrap().detections.first() else {
                    continue;
                };
                let e = err(&det.pose);
                best_turn_err = best_turn_err.min(e);
                if det.score > best.1 {
                    best = (e, det.score);
                }
                println!(
                    "{stem} {} parent {pi} (err {:.3}, score {:.2}) turn {:3}: err {e:.3} score {:.2}",
                    o.model,
                    err(&c.proposal.pose),
                    c.coverage.unwrap(),
                    k * 30,
                    det.score
                );
            }
        }
        base_ok += usize::from(top.0 < 0.1);
        oracle_ok += usize::from(best.0 < 0.1);
        reach += usize::from(top.0 < 0.1 || best_turn_err < 0.1);
        println!(
            "SCENE {stem} {} top err {:.3} score {:.2} -> best {:.3} score {:.2}; best turn err {best_turn_err:.3}",
            o.model, top.0, top.1, best.0, best.1
        );
    }
    println!(
        "TOTAL correct tops {base_ok} -> {oracle_ok}; a correct pose among the top and the turns {reach}"
    );
}
