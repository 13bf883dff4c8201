//! Screening-score data: every screened candidate (the first `score_top` by inliers, after the
//! screening's refinement) of the session on each scene of a folder, one JSON line each (kind
//! `pre`): scene, model, symmetric Eq. 9 error and `verification_features`
//! (src/session/weights.rs: the screening's coverages, inliers, size and the outline's colour
//! evidence; G(P) too, which the screening does not read). The data of the screening weights
//! (`screen` of data/score_weights.json, `scripts/train_verify.py --kind pre --columns ...`).
//! `collect_screen SCENES N known|unknown [FIRST] > out.jsonl`
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::session::{Session, SessionOptions, Stage, Units};

fn main() {
    let common::SceneArgs {
        dir,
        n,
        known,
        first,
    } = common::SceneArgs::from_env();
    let dir = dir.as_path();
    for i in first..first + n {
        let Some(common::SceneCase {
            stem,
            object: o,
            mesh,
            photo,
        }) = common::load_scene(dir, i)
        else {
            break;
        };
        let opts = SessionOptions {
            focal_px: known.then_some(o.focal_px),
            full_top: usize::MAX,
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        while s.stage() != Stage::Refinement && s.stage() != Stage::Done {
            s.step(&mut Units(1)).unwrap();
        }
        let sym = detect_symmetry(&mesh);
        let scene = format!("{}/{stem}", dir.display());
        for c in s.scored() {
            let Some(x) = s.verification_features(c) else {
                continue;
            };
            let err = symmetric_pose_error(mesh.positions(), &sym, &c.proposal.pose, &o.pose);
            println!(
                "{}",
                serde_json::json!({"scene": scene, "model": o.model, "kind": "pre", "err": err, "x": x})
            );
        }
    }
}
