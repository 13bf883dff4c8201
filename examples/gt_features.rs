//! Diagnostic: the verification features of the true pose (given as the session's start), before and
//! after its refinement, next to the reported top's. `gt_features SCENES N [FIRST]` (scenes FIRST..N)
mod common;

use finepose::eval::symmetry::{detect_symmetry, symmetric_pose_error};
use finepose::session::{Session, SessionOptions, Stage, Units, VERIFY_DIM};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::Path::new(&args[1]);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let first: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0);
    for i in first..n {
        let Some(common::SceneCase {
            stem,
            object: o,
            mesh,
            photo,
        }) = common::load_scene(dir, i)
        else {
            break;
        };
        let scale = photo.scale;
        let sym = detect_symmetry(&mesh);
        let opts = SessionOptions {
            focal_px: Some(o.focal_px),
            initial: Some((o.pose, o.focal_px * scale)),
            ..SessionOptions::default()
        };
        let mut s = Session::new(mesh.clone(), photo, opts).unwrap();
        while s.stage() != Stage::Refinement && s.stage() != Stage::Done {
            s.step(&mut Units(1)).unwrap();
        }
        let pre = s.verification_features(&s.scored()[0]).unwrap();
        let pre_score = s.verification_score(&s.scored()[0]).unwrap_or(f64::NAN);
        s.run(|_| {}).unwrap();
        let c = &s.scored()[0];
        let post = s.verification_features(c).unwrap();
        let err = symmetric_pose_error(mesh.positions(), &sym, &c.proposal.pose, &o.pose);
        let best_other = s
            .scored()
            .iter()
            .skip(1)
            .filter(|c| c.coverage.is_some())
            .max_by(|a, b| a.coverage.partial_cmp(&b.coverage).unwrap());
        // The features without the bias (the last entry).
        let f = |x: &[f64]| {
            x[..VERIFY_DIM - 1]
                .iter()
                .map(|v| format!("{v:.2}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        println!(
            "{stem} {:16} gt score {pre_score:.2} [{}]",
            o.model,
            f(&pre)
        );
        println!(
            "{stem} {:16} refined err {err:.3} score {:.2} [{}]",
            "",
            c.coverage.unwrap_or(f64::NAN),
            f(&post)
        );
        if let Some(b) = best_other {
            let e = symmetric_pose_error(mesh.positions(), &sym, &b.proposal.pose, &o.pose);
            println!(
                "{stem} {:16} other err {e:.3} score {:.2} [{}]",
                "",
                b.coverage.unwrap_or(f64::NAN),
                f(&s.verification_features(b).unwrap())
            );
        }
    }
}
