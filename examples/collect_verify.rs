//! Verification-score data: the candidates of the session on each scene of a folder, one JSON line
//! each: scene, kind (`pre`: a scored candidate before refinement, with `err_refined` when it was
//! refined; `refined`: a refined, verified candidate, with its pose: R column-major, then t),
//! symmetric Eq. 9 error, and the candidate's features (`verification_features` in src/session.rs).
//! `collect_verify SCENES N known|unknown [FIRST] > out.jsonl`
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::session::{Session, SessionOptions, Stage, Units};

fn main() {
    let common::SceneArgs { dir, n, known, first } = common::SceneArgs::from_env();
    let dir = dir.as_path();
    for i in first..first + n {
        let Some(common::SceneCase { stem, object, mesh, photo }) = common::load_scene(dir, i) else { break };
        let o = &object;
        let opts = SessionOptions { focal_px: known.then_some(o.focal_px), ..SessionOptions::default() };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        while s.stage() != Stage::Refinement && s.stage() != Stage::Done {
            s.step(&mut Units(1)).unwrap();
        }
        let sym = detect_symmetry(&mesh);
        let err = |c: &finepose::session::ScoredCandidate| symmetric_pose_error(mesh.positions(), &sym, &c.proposal.pose, &o.pose);
        let pre: Vec<_> = s.scored().iter().map(|c| (err(c), s.verification_features(c))).collect();
        s.run(|_| {}).unwrap();
        let scene = format!("{}/{stem}", dir.display());
        for (c, (e, x)) in s.scored().iter().zip(&pre) {
            let Some(x) = x else { continue };
            let refined = c.coverage.is_some().then(|| err(c));
            println!("{}", serde_json::json!({"scene": scene, "model": o.model, "kind": "pre", "err": e, "err_refined": refined, "x": x}));
        }
        for c in s.scored().iter().filter(|c| c.coverage.is_some()) {
            let Some(x) = s.verification_features(c) else { continue };
            let (r, t) = (c.proposal.pose.rotation, c.proposal.pose.translation);
            let pose: Vec<f64> = r.iter().copied().chain(t.iter().copied()).collect();
            println!("{}", serde_json::json!({"scene": scene, "model": o.model, "kind": "refined", "err": err(c), "x": x, "pose": pose}));
        }
    }
}
