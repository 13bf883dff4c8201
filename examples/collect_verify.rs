//! Verification-score data: every refined (verified) candidate of the session on each scene of a
//! folder, one JSON line each: scene, symmetric Eq. 9 error, and the candidate's features
//! (`verification_features` in src/session.rs). `collect_verify SCENES N known|unknown [FIRST] > out.jsonl`
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::session::{Session, SessionOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let known = args.get(3).map(|s| s == "known").unwrap_or(true);
    let first: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0);
    for i in first..first + n {
        let Some(common::SceneCase { stem, object, mesh, photo }) = common::load_scene(dir, i) else { break };
        let o = &object;
        let opts = SessionOptions { focal_px: known.then_some(o.focal_px), ..SessionOptions::default() };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        s.run(|_| {}).unwrap();
        let sym = detect_symmetry(&mesh);
        for c in s.scored() {
            let Some(x) = s.verification_features(c) else { continue };
            let err = symmetric_pose_error(mesh.positions(), &sym, &c.proposal.pose, &o.pose);
            println!("{}", serde_json::json!({"scene": format!("{}/{stem}", dir.display()), "model": o.model, "err": err, "x": x}));
        }
    }
}
